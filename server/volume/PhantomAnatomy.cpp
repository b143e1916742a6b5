#include "volume/PhantomAnatomy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

#include "volume/PhantomRandom.hpp"

namespace slabcast::volume {

namespace {

constexpr double PI = 3.141592653589793;

// The body outline and its layers, as ellipses in an axial plane centred at (0, BODY_Y).
constexpr double BODY_Y = 8;
constexpr double BODY_A = 160;  // 320 mm wide
constexpr double BODY_B = 115;  // 230 mm deep
constexpr double SKIN_MM = 2;
constexpr double FAT_END_MM = 14;                // subcutaneous fat from 2 to 14 mm deep
constexpr double THORAX_A = 130, THORAX_B = 85;  // inner surface of the chest wall (pleura)
constexpr double RIB_A = 137, RIB_B = 93;        // rib centre lines, between muscle and pleura
constexpr double DIAPHRAGM_MM = 4;

// Independent of the noise seed: the anatomy must not change when the seed does.
constexpr uint64_t ANATOMY_SEED = 0x43686573744354ull;

double ellipseQ(double x, double y, double a, double b) {
    return (x * x) / (a * a) + (y * y) / (b * b);
}

// The upper thorax narrows towards the thoracic inlet; ribs and pleura narrow with it while the
// shoulders' muscle fills the space outside them.
double thoraxScaleX(double z) {
    if (z <= 30) {
        return 1.0;
    }
    const double t = (z - 30) / 120;
    return std::sqrt(std::max(0.36, 1 - t * t));
}

// Half-width of the mediastinum (and the spine's paravertebral tissue) by depth: the lungs lie
// outside it. Piecewise linear in y.
double mediastinumHalfWidth(double y) {
    static constexpr std::array<glm::dvec2, 9> TABLE{
        {{-60, 6}, {-30, 14}, {-10, 20}, {20, 20}, {30, 24}, {60, 26}, {75, 34}, {85, 40}, {100, 48}}};
    if (y <= TABLE.front().x) {
        return TABLE.front().y;
    }
    for (std::size_t n = 1; n < TABLE.size(); ++n) {
        if (y <= TABLE[n].x) {
            const double f = (y - TABLE[n - 1].x) / (TABLE[n].x - TABLE[n - 1].x);
            return TABLE[n - 1].y + f * (TABLE[n].y - TABLE[n - 1].y);
        }
    }
    return TABLE.back().y;
}

// Height of the diaphragm's upper surface: two domes, the right (liver) higher than the left, whose
// upper envelope leaves the deep costophrenic recesses laterally and posteriorly. qy is the row's
// ((y - 15) / 90)^2.
constexpr double DOME_RIGHT_TOP = -55, DOME_LEFT_TOP = -70, DOME_DEPTH = 55;
double diaphragmZ(double x, double qy) {
    constexpr double inv = 1.0 / (65.0 * 65.0);
    const double right = DOME_RIGHT_TOP - DOME_DEPTH * ((x + 65) * (x + 65) * inv + qy);
    const double left = DOME_LEFT_TOP - DOME_DEPTH * ((x - 65) * (x - 65) * inv + qy);
    return std::max(right, left);
}

double lungHu(double y) {
    // Dependent (posterior) lung is slightly denser, as in a supine patient.
    return PHANTOM_LUNG_HU + std::clamp(0.09 * (y - 8), -15.0, 15.0);
}

// Half the width of an ellipse of semi-axes (a, b) at height dy from its centre; negative outside.
double halfWidth(double a, double b, double dy) {
    const double f = 1 - (dy * dy) / (b * b);
    return f >= 0 ? a * std::sqrt(f) : -1.0;
}

enum class Tissue { Air, Skin, Fat, Muscle, Lung, Liver, Stomach, StomachGas, Spleen };

// Everything about the background that depends on the row (y, z) alone, so that a voxel costs a few
// comparisons. The scalar and the row paths both go through it and so agree to the bit.
struct BackgroundRow {
    double y = 0, z = 0;
    double body = -1, skin = -1, fat = -1, thorax = -1;  // half-widths of the body's layers
    double mediastinum = 0;
    double apex = 1e300;  // half-width of each apical lung ellipse about x = +-APEX_X; infinite below
    double qy = 0;
    bool belowDomes = false;  // some x of this row may lie under the diaphragm
    int16_t lungValue = PHANTOM_LUNG_HU;

    static constexpr double APEX_X = 62, APEX_START_Z = 10, APEX_TOP_Z = 114;

    BackgroundRow(double yMm, double zMm) : y(yMm), z(zMm) {
        const double dy = y - BODY_Y;
        body = halfWidth(BODY_A, BODY_B, dy);
        skin = halfWidth(BODY_A - SKIN_MM, BODY_B - SKIN_MM, dy);
        fat = halfWidth(BODY_A - FAT_END_MM, BODY_B - FAT_END_MM, dy);
        thorax = halfWidth(THORAX_A * thoraxScaleX(z), THORAX_B, dy);
        mediastinum = mediastinumHalfWidth(y);
        if (z > APEX_START_Z) {
            // The lung apices: each lung is also inside an ellipse that shrinks to nothing at the top.
            const double t = (z - APEX_START_Z) / (APEX_TOP_Z - APEX_START_Z);
            const double s2 = 1 - t * t;
            const double f = s2 - ((y - 18) / 90) * ((y - 18) / 90);
            apex = f > 0 ? 68 * std::sqrt(f) : -1.0;
        }
        qy = (y - 15) * (y - 15) / (90.0 * 90.0);
        belowDomes = z < DOME_RIGHT_TOP - DOME_DEPTH * qy;
        lungValue = static_cast<int16_t>(std::lround(lungHu(y)));
    }

    Tissue at(double x) const {
        const double ax = std::abs(x);
        if (ax > body) {
            return Tissue::Air;
        }
        if (ax > skin) {
            return Tissue::Skin;
        }
        if (ax > fat) {
            return Tissue::Fat;
        }
        if (ax > thorax) {
            return Tissue::Muscle;
        }
        if (belowDomes) {
            const double zd = diaphragmZ(x, qy);
            if (z < zd - DIAPHRAGM_MM) {
                if (x < 20) {
                    return Tissue::Liver;
                }
                if (x > 50 && y > 35) {
                    return Tissue::Spleen;
                }
                // The fundus's gas bubble sits just under the left dome.
                const double gz = (z - (zd - 20)) / 13;
                if (ellipseQ(x - 60, y + 15, 35, 30) + gz * gz < 1) {
                    return Tissue::StomachGas;
                }
                return Tissue::Stomach;
            }
            if (z < zd) {
                return Tissue::Muscle;
            }
        }
        if (ax < mediastinum) {
            return Tissue::Fat;
        }
        if (std::abs(ax - APEX_X) > apex) {
            return Tissue::Muscle;
        }
        return Tissue::Lung;
    }

    int16_t hu(double x) const {
        switch (at(x)) {
            case Tissue::Air:
            case Tissue::StomachGas:
                return PHANTOM_AIR_HU;
            case Tissue::Skin:
                return PHANTOM_SKIN_HU;
            case Tissue::Fat:
                return PHANTOM_FAT_HU;
            case Tissue::Muscle:
            case Tissue::Spleen:
                return PHANTOM_MUSCLE_HU;
            case Tissue::Lung:
                return lungValue;
            case Tissue::Liver:
                return PHANTOM_LIVER_HU;
            case Tissue::Stomach:
                return PHANTOM_STOMACH_HU;
        }
        return PHANTOM_AIR_HU;
    }
};

// Parameters of a branching tube tree (pulmonary arteries, veins, airways).
struct TreeParams {
    double minRadiusMm;
    double lengthPerRadius;
    double minLengthMm;
    double majorRatioLo, majorRatioHi;  // radius of the continuing branch / parent
    double minorRatioLo, minorRatioHi;  // radius of the side branch / parent
    double majorAngleLoDeg, majorAngleHiDeg;
    double minorAngleLoDeg, minorAngleHiDeg;
    double outwardBias;  // pull towards "away from the hilum", which spreads the tree through the lung
    int maxDepth;
};

glm::dvec3 rotateAbout(glm::dvec3 v, glm::dvec3 unitAxis, double angle) {
    return v * std::cos(angle) + glm::cross(unitAxis, v) * std::sin(angle) +
           unitAxis * glm::dot(unitAxis, v) * (1 - std::cos(angle));
}

// Grows one tree depth first into out: a capsule per branch, in a fixed order for a given random stream.
class TreeGrower {
  public:
    static constexpr std::size_t MAX_SEGMENTS = 60000;  // a bound on memory and time, never reached

    TreeGrower(const TreeParams& params, PhantomRandom& random,
               std::function<bool(const PhantomCapsule&)> allowed, std::vector<PhantomCapsule>& out)
        : mParams(params), mRandom(random), mAllowed(std::move(allowed)), mOut(out) {}

    void grow(glm::dvec3 hilum, glm::dvec3 start, glm::dvec3 dir, double radius, double phi, int depth) {
        if (radius < mParams.minRadiusMm || depth > mParams.maxDepth || mOut.size() > MAX_SEGMENTS) {
            return;
        }
        const double nominal =
            (mParams.lengthPerRadius * radius + mParams.minLengthMm) * mRandom.uniform(0.8, 1.2);
        // A branch that would leave the lung first tries a few nearby directions and shorter lengths,
        // which lets the trees fill the lung up to the pleura instead of dying at the first wall.
        glm::dvec3 end = start + dir * nominal;
        bool found = depth == 0;
        for (int attempt = 0; attempt < 4 && !found; ++attempt) {
            glm::dvec3 d = dir;
            if (attempt > 0) {
                const glm::dvec3 h = std::abs(dir.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
                const glm::dvec3 axis =
                    rotateAbout(glm::normalize(glm::cross(dir, h)), dir, mRandom.uniform(0, 2 * PI));
                d = rotateAbout(dir, axis, (10.0 + 8.0 * attempt) * PI / 180);
            }
            const double length = nominal * (attempt < 3 ? 1.0 : 0.6);
            end = start + d * length;
            if (mAllowed(PhantomCapsule{start, end, radius})) {
                found = true;
                dir = d;
            }
        }
        if (!found) {
            return;
        }
        mOut.push_back({start, end, radius});

        // Successive branching planes turn by about 90 degrees, as in real bronchovascular trees.
        const glm::dvec3 helper = std::abs(dir.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
        const glm::dvec3 e1 = glm::normalize(glm::cross(dir, helper));
        const glm::dvec3 e2 = glm::cross(dir, e1);
        const double childPhi = phi + PI / 2 + mRandom.uniform(-0.5, 0.5);
        const glm::dvec3 normal = std::cos(childPhi) * e1 + std::sin(childPhi) * e2;
        const glm::dvec3 outward = glm::length(end - hilum) > 1e-9 ? glm::normalize(end - hilum) : dir;
        const double degToRad = PI / 180;

        const double majorAngle =
            mRandom.uniform(mParams.majorAngleLoDeg, mParams.majorAngleHiDeg) * degToRad;
        const double minorAngle =
            -mRandom.uniform(mParams.minorAngleLoDeg, mParams.minorAngleHiDeg) * degToRad;
        const double majorRadius = radius * mRandom.uniform(mParams.majorRatioLo, mParams.majorRatioHi);
        const double minorRadius = radius * mRandom.uniform(mParams.minorRatioLo, mParams.minorRatioHi);
        const glm::dvec3 majorDir =
            glm::normalize(rotateAbout(dir, normal, majorAngle) + mParams.outwardBias * outward);
        const glm::dvec3 minorDir =
            glm::normalize(rotateAbout(dir, normal, minorAngle) + mParams.outwardBias * outward);
        grow(hilum, end, majorDir, majorRadius, childPhi, depth + 1);
        grow(hilum, end, minorDir, minorRadius, childPhi + PI / 4, depth + 1);
    }

  private:
    const TreeParams& mParams;
    PhantomRandom& mRandom;
    std::function<bool(const PhantomCapsule&)> mAllowed;
    std::vector<PhantomCapsule>& mOut;
};

struct TreeRoot {
    glm::dvec3 dir;
    double radiusMm;
};

void addCapsuleChain(std::vector<PhantomShape>& shapes, const std::vector<glm::dvec3>& points,
                     double radiusMm, int16_t hu) {
    for (std::size_t n = 1; n < points.size(); ++n) {
        shapes.emplace_back(PhantomCapsule{points[n - 1], points[n], radiusMm}, hu);
    }
}

// A bone tube: a cortex capsule chain, then its marrow over it.
void addBoneChain(std::vector<PhantomShape>& shapes, const std::vector<glm::dvec3>& points, double outerMm,
                  double innerMm, int16_t cortexHu = PHANTOM_CORTEX_HU) {
    addCapsuleChain(shapes, points, outerMm, cortexHu);
    addCapsuleChain(shapes, points, innerMm, PHANTOM_MARROW_HU);
}

void addSpine(std::vector<PhantomShape>& shapes) {
    constexpr double BODY_CY = 45, CANAL_CY = 72;
    constexpr int16_t DISC_HU = 80, CANAL_HU = 25, ARCH_HU = 800;  // the thin arch is mostly cortex
    constexpr double cortexMm = 1.6;
    shapes.emplace_back(PhantomCylinder{{0, CANAL_CY}, {8, 8}, -200, 200}, CANAL_HU);
    for (int n = 0; n < 12; ++n) {
        const double zc = 110 - 24.0 * n;
        const glm::dvec2 semi{17 + 0.5 * n, 14 + 0.4 * n};
        shapes.emplace_back(PhantomCylinder{{0, BODY_CY}, semi, zc - 12, zc + 12}, DISC_HU);
        shapes.emplace_back(PhantomCylinder{{0, BODY_CY}, semi, zc - 9.5, zc + 9.5}, PHANTOM_CORTEX_HU);
        shapes.emplace_back(
            PhantomCylinder{{0, BODY_CY}, semi - cortexMm, zc - 9.5 + cortexMm, zc + 9.5 - cortexMm},
            PHANTOM_MARROW_HU);
        // Neural arch (pedicles and laminae) around the canal, spinous and transverse processes.
        shapes.emplace_back(PhantomCylinder{{0, CANAL_CY}, {14, 13.5}, zc - 7, zc + 7, {8, 8}}, ARCH_HU);
        addBoneChain(shapes, {{0, 84, zc}, {0, 104, zc - 14}}, 4.5, 2.5, ARCH_HU);
        for (const double s : {-1.0, 1.0}) {
            addBoneChain(shapes, {{s * 8, 74, zc + 1}, {s * 30, 84, zc + 3}}, 4.5, 2.5, ARCH_HU);
        }
    }
}

void addRibs(std::vector<PhantomShape>& shapes) {
    // Where each costal cartilage of ribs 1-7 meets the sternum.
    static constexpr std::array<double, 7> STERNAL_Z{70, 42, 24, 6, -14, -34, -54};
    constexpr int SEGMENTS = 24;
    for (const double s : {-1.0, 1.0}) {
        for (int k = 1; k <= 12; ++k) {
            const double zHead = 116 - 24.0 * (k - 1);
            const double drop = 40 + 5.0 * k;
            constexpr double phiStart = 0.30;
            const auto pointAt = [&](double phi) {
                const double u = (phi - phiStart) / (PI - phiStart);
                const double z = zHead - 1 - drop * std::pow(std::max(0.0, u), 1.6);
                const double a = RIB_A * thoraxScaleX(z);
                return glm::dvec3{s * a * std::sin(phi), BODY_Y + RIB_B * std::cos(phi), z};
            };
            // The angle where the rib's lateral offset is xMm on the anterior half.
            const auto anteriorPhi = [&](double xMm, double zGuess) {
                return PI - std::asin(std::min(0.95, xMm / (RIB_A * thoraxScaleX(zGuess))));
            };
            double phiEnd = 0;
            if (k <= 7) {
                phiEnd = anteriorPhi(70, zHead - drop * 0.7);
            } else if (k <= 10) {
                phiEnd = anteriorPhi(95, zHead - drop * 0.6);
            } else {
                phiEnd = k == 11 ? 1.9 : 1.5;
            }
            std::vector<glm::dvec3> points{{s * 17, 57, zHead}, {s * 31, 82, zHead - 1}};
            for (int n = 0; n <= SEGMENTS; ++n) {
                points.push_back(pointAt(phiStart + (phiEnd - phiStart) * n / SEGMENTS));
            }
            addBoneChain(shapes, points, 4.2, 2.6);
            if (k <= 7) {
                const glm::dvec3 boneEnd = points.back();
                const double zSternum = STERNAL_Z[static_cast<std::size_t>(k - 1)];
                const double phiSternum = anteriorPhi(14, zSternum);
                std::vector<glm::dvec3> cartilage;
                for (int n = 0; n <= 6; ++n) {
                    const double f = n / 6.0;
                    const double phi = phiEnd + (phiSternum - phiEnd) * f;
                    const double z = boneEnd.z + (zSternum - boneEnd.z) * f;
                    const double a = RIB_A * thoraxScaleX(z);
                    cartilage.push_back({s * a * std::sin(phi), BODY_Y + RIB_B * std::cos(phi), z});
                }
                addCapsuleChain(shapes, cartilage, 3.5, PHANTOM_CARTILAGE_HU);
            }
        }
    }
}

void addSternumAndShoulders(std::vector<PhantomShape>& shapes) {
    // Manubrium, body and xiphoid, each a cortex shell around marrow.
    struct Part {
        double zMin, zMax, halfWidth, halfDepth;
    };
    constexpr double CY = -87, cortexMm = 1.6;
    for (const Part& p : {Part{40, 80, 24, 7}, Part{-62, 40, 14, 6}, Part{-88, -62, 7, 4.5}}) {
        shapes.emplace_back(PhantomCylinder{{0, CY}, {p.halfWidth, p.halfDepth}, p.zMin, p.zMax},
                            PHANTOM_CORTEX_HU);
        shapes.emplace_back(PhantomCylinder{{0, CY},
                                            {p.halfWidth - cortexMm, p.halfDepth - cortexMm},
                                            p.zMin + cortexMm,
                                            p.zMax - cortexMm},
                            PHANTOM_MARROW_HU);
    }
    constexpr int16_t SCAPULA_HU = 700;  // a plate thinner than cortex plus marrow would resolve
    for (const double s : {-1.0, 1.0}) {
        // Clavicle, from the sternoclavicular joint out to the acromion.
        addBoneChain(shapes, {{s * 22, -92, 82}, {s * 70, -86, 98}, {s * 110, -72, 108}, {s * 130, -55, 112}},
                     6, 3.5);
        // Scapula: a thin plate behind the upper ribs, tangent to the back.
        shapes.emplace_back(PhantomEllipsoid{{s * 92, 82, 70}, {50, 3.5, 55}, -s * 34 * PI / 180},
                            SCAPULA_HU);
    }
}

}  // namespace

const std::vector<PhantomNodule>& phantomNodules() {
    static const std::vector<PhantomNodule> NODULES{
        {{-78, -12, 72}, 20, 45},   // right upper lobe
        {{84, 28, 52}, 12, 60},     // left upper lobe
        {{-88, 48, -50}, 8, 35},    // right lower lobe
        {{92, 42, -40}, 6, 70},     // left lower lobe
        {{-72, -48, -8}, 5, 50},    // right middle lobe
        {{58, -58, 22}, 4, 80},     // left upper lobe, anterior
        {{-58, 62, 40}, 3, 30},     // right upper lobe, posterior
        {{104, -14, -18}, 10, 40},  // lingula
        {{-108, 22, -28}, 15, 55},  // right lower lobe, lateral
    };
    return NODULES;
}

const std::vector<PhantomLandmark>& phantomLandmarks() {
    static const std::vector<PhantomLandmark> LANDMARKS{
        {"air", {0, -150, 0}, PHANTOM_AIR_HU, 0},
        {"subcutaneous fat", {-152, BODY_Y, 0}, PHANTOM_FAT_HU, 0},
        {"right lung", {-95, 20, 10}, PHANTOM_LUNG_HU, 15},
        {"left lung", {95, 20, 10}, PHANTOM_LUNG_HU, 15},
        {"heart", {18, -22, -50}, PHANTOM_BLOOD_HU, 0},
        {"liver", {-60, 0, -115}, PHANTOM_LIVER_HU, 0},
        {"vertebral body", {0, 45, -10}, PHANTOM_MARROW_HU, 0},
        {"sternum", {0, -87, 0}, PHANTOM_MARROW_HU, 0},
        {"trachea", {0, -3, 100}, PHANTOM_AIR_HU, 0},
    };
    return LANDMARKS;
}

int16_t PhantomAnatomy::backgroundHu(double xMm, double yMm, double zMm) const {
    return BackgroundRow(yMm, zMm).hu(xMm);
}

void PhantomAnatomy::backgroundRow(double yMm, double zMm, const double* xsMm, int count,
                                   int16_t* out) const {
    const BackgroundRow row(yMm, zMm);
    if (row.body < 0) {
        std::fill(out, out + count, PHANTOM_AIR_HU);
        return;
    }
    for (int i = 0; i < count; ++i) {
        out[i] = row.hu(xsMm[i]);
    }
}

bool PhantomAnatomy::isLung(glm::dvec3 pMm) const {
    return BackgroundRow(pMm.y, pMm.z).at(pMm.x) == Tissue::Lung;
}

PhantomAnatomy::PhantomAnatomy() {
    // Mediastinum: pericardial fat, heart, great vessels, oesophagus. Blood and muscle look alike
    // without contrast; the fat around them is what outlines them.
    const PhantomEllipsoid heart{{18, -22, -50}, {62, 48, 50}, -30 * PI / 180};
    mMediastinum.emplace_back(PhantomEllipsoid{heart.centreMm, heart.semiAxesMm + 5.0, heart.angleRad},
                              PHANTOM_FAT_HU);
    mMediastinum.emplace_back(heart, PHANTOM_BLOOD_HU);
    addCapsuleChain(mMediastinum, {{6, -25, -10}, {4, -30, 48}}, 14, PHANTOM_BLOOD_HU);  // ascending aorta
    addCapsuleChain(mMediastinum,
                    {{4, -30, 48}, {14, -24, 62}, {26, -6, 64}, {30, 12, 56}, {28, 22, 42}, {26, 26, -140}},
                    12, PHANTOM_BLOOD_HU);                                                // arch, descending
    addCapsuleChain(mMediastinum, {{22, -38, -8}, {20, -22, 14}}, 13, PHANTOM_BLOOD_HU);  // pulmonary trunk
    addCapsuleChain(mMediastinum, {{20, -22, 14}, {44, 2, 22}}, 10, PHANTOM_BLOOD_HU);    // left PA
    addCapsuleChain(mMediastinum, {{20, -22, 14}, {6, -8, 14}, {-44, -6, 4}}, 10,
                    PHANTOM_BLOOD_HU);                                                       // right PA
    addCapsuleChain(mMediastinum, {{-22, -14, 130}, {-20, -14, -5}}, 10, PHANTOM_BLOOD_HU);  // SVC
    addCapsuleChain(mMediastinum, {{-40, 14, -24}, {8, 8, -35}}, 7,
                    PHANTOM_BLOOD_HU);  // right pulmonary veins
    addCapsuleChain(mMediastinum, {{42, 16, -22}, {8, 8, -35}}, 7, PHANTOM_BLOOD_HU);  // left pulmonary veins
    addCapsuleChain(mMediastinum, {{3, 20, 130}, {10, 24, -140}}, 8, PHANTOM_MUSCLE_HU);  // oesophagus
    addCapsuleChain(mMediastinum, {{3, 20, 130}, {10, 24, -140}}, 2, PHANTOM_AIR_HU);
    mShapes = mMediastinum;

    // The central airways, kept out of by the vessel trees too.
    const glm::dvec3 carina{0, 2, 25};
    const glm::dvec3 rightBronchus{-34, 8, 6}, leftBronchus{40, 10, 0};
    std::vector<PhantomCapsule> centralAirways{
        {{0, -8, 130}, carina, 9.5}, {carina, rightBronchus, 7.5}, {carina, leftBronchus, 7}};
    for (const PhantomCapsule& c : centralAirways) {
        mMediastinum.emplace_back(c, PHANTOM_AIR_HU);
    }

    PhantomRandom random(ANATOMY_SEED);
    // The trees keep clear of the nodules and of the lung landmarks, so that those read their own value
    // at any resolution.
    std::vector<PhantomShape> keepOut;
    for (const PhantomNodule& n : phantomNodules()) {
        keepOut.emplace_back(PhantomEllipsoid{n.centreMm, glm::dvec3(n.diameterMm / 2 + 3), 0}, n.hu);
    }
    for (const PhantomLandmark& l : phantomLandmarks()) {
        if (isLung(l.pointMm)) {
            keepOut.emplace_back(PhantomEllipsoid{l.pointMm, glm::dvec3(10), 0}, l.hu);
        }
    }
    const auto inLung = [this](glm::dvec3 p, double marginMm) {
        for (const glm::dvec3 d :
             {glm::dvec3(0), glm::dvec3(1, 0, 0), glm::dvec3(-1, 0, 0), glm::dvec3(0, 1, 0),
              glm::dvec3(0, -1, 0), glm::dvec3(0, 0, 1), glm::dvec3(0, 0, -1)}) {
            if (!isLung(p + marginMm * d)) {
                return false;
            }
        }
        return std::none_of(mMediastinum.begin(), mMediastinum.end(),
                            [&](const PhantomShape& s) { return s.contains(p, marginMm); });
    };
    const auto allowed = [&](const PhantomCapsule& c) {
        // Ends keep a few mm from the pleura, which leaves the subpleural lung nearly free of visible
        // vessels as in real scans.
        if (!inLung(c.bMm, c.radiusMm + 2.5) || !inLung(0.5 * (c.aMm + c.bMm), c.radiusMm + 1.0)) {
            return false;
        }
        // A sphere is clear of the tube when its centre is farther than both radii from the axis.
        return std::none_of(keepOut.begin(), keepOut.end(), [&](const PhantomShape& s) {
            const auto& e = std::get<PhantomEllipsoid>(s.geometry);
            return PhantomShape(c, 0).contains(e.centreMm, e.semiAxesMm.x);
        });
    };

    // Pulmonary arteries and veins: asymmetric (monopodial) branching from the hila down to 0.45 mm,
    // one root per bronchopulmonary segment (directions for the right lung; the left mirrors them).
    const TreeParams vesselParams{0.45, 4.0, 3.0, 0.8, 0.9, 0.6, 0.8, 8, 20, 35, 60, 0.25, 30};
    std::vector<PhantomCapsule> vessels;
    TreeGrower vesselGrower(vesselParams, random, allowed, vessels);
    const auto growAll = [&](TreeGrower& grower, glm::dvec3 hilum, const std::vector<TreeRoot>& roots) {
        for (const TreeRoot& r : roots) {
            grower.grow(hilum, hilum, glm::normalize(r.dir), r.radiusMm, random.uniform(0, 2 * PI), 0);
        }
    };
    static constexpr std::array<glm::dvec3, 10> SEGMENTS{{{-0.3, -0.2, 1.0},
                                                          {-0.6, 0.4, 0.8},
                                                          {-0.5, -0.8, 0.5},
                                                          {-0.9, -0.4, 0.1},
                                                          {-0.4, -0.9, -0.3},
                                                          {-0.3, 0.95, 0.1},
                                                          {-0.6, 0.2, -0.8},
                                                          {-0.4, -0.4, -0.9},
                                                          {-0.2, 0.7, -0.7},
                                                          {-0.9, 0.3, -0.4}}};
    const auto segmentRoots = [&](double side, double radiusMm) {
        std::vector<TreeRoot> roots;
        for (const glm::dvec3& d : SEGMENTS) {
            const glm::dvec3 jitter{random.uniform(-0.15, 0.15), random.uniform(-0.15, 0.15),
                                    random.uniform(-0.15, 0.15)};
            roots.push_back({glm::dvec3(-side * d.x, d.y, d.z) + jitter, radiusMm});
        }
        return roots;
    };
    growAll(vesselGrower, {-44, -6, 4}, segmentRoots(-1, 3.4));    // right pulmonary artery
    growAll(vesselGrower, {44, 2, 22}, segmentRoots(1, 3.4));      // left pulmonary artery
    growAll(vesselGrower, {-40, 14, -24}, segmentRoots(-1, 3.2));  // right pulmonary veins
    growAll(vesselGrower, {42, 16, -22}, segmentRoots(1, 3.2));    // left pulmonary veins
    for (const PhantomCapsule& c : vessels) {
        mShapes.emplace_back(c, PHANTOM_BLOOD_HU);
    }
    mVesselSegments = vessels.size();

    // Airways: walls first, then every lumen, so that the junctions stay open.
    const TreeParams airwayParams{1.4, 3.5, 3.0, 0.8, 0.88, 0.65, 0.78, 10, 25, 30, 50, 0.25, 12};
    std::vector<PhantomCapsule> airways = centralAirways;
    TreeGrower airwayGrower(airwayParams, random, allowed, airways);
    growAll(airwayGrower, rightBronchus,
            {{{-0.7, 0.1, 0.7}, 4.5}, {{-0.5, -0.75, -0.4}, 3.5}, {{-0.3, 0.5, -0.8}, 4.5}});
    growAll(airwayGrower, leftBronchus,
            {{{0.5, -0.1, 0.85}, 4.5}, {{0.55, -0.7, -0.4}, 3.5}, {{0.3, 0.5, -0.8}, 4.5}});
    for (const PhantomCapsule& c : airways) {
        mShapes.emplace_back(c, PHANTOM_MUSCLE_HU);
    }
    for (PhantomCapsule c : airways) {
        // Trachea and main bronchi have a 2.5 mm wall (cartilage rings), smaller airways a thinner one.
        c.radiusMm -= c.radiusMm >= 6.5 ? 2.5 : std::max(0.8, 0.2 * c.radiusMm);
        mShapes.emplace_back(c, PHANTOM_AIR_HU);
    }
    mAirwaySegments = airways.size();

    for (const PhantomNodule& n : phantomNodules()) {
        mShapes.emplace_back(PhantomEllipsoid{n.centreMm, glm::dvec3(n.diameterMm / 2), 0}, n.hu);
    }

    addSpine(mShapes);
    addRibs(mShapes);
    addSternumAndShoulders(mShapes);
}

}  // namespace slabcast::volume
