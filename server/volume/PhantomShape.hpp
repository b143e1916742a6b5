#pragma once
// One primitive of the chest phantom: a solid that paints a single HU value over whatever was painted
// before it (so a list of shapes is in priority order, last wins). Coordinates are millimetres in volume
// space (proto::VolumeShape::voxelCenterMm: origin at the volume's centre, x to the patient's left,
// y to posterior, z to superior). A value type; any thread may use it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <variant>

#include <glm/glm.hpp>

namespace slabcast::volume {

// Points within radiusMm of the segment aMm-bMm: vessels, airways, ribs, spinal processes.
struct PhantomCapsule {
    glm::dvec3 aMm{0};
    glm::dvec3 bMm{0};
    double radiusMm = 1;
};

// An ellipsoid whose x and y semi-axes are turned by angleRad about z (from +x towards +y).
struct PhantomEllipsoid {
    glm::dvec3 centreMm{0};
    glm::dvec3 semiAxesMm{1};
    double angleRad = 0;
};

// A z-aligned elliptic cylinder from zMinMm to zMaxMm, hollow inside innerSemiAxesMm when those are
// positive (the neural arch around the spinal canal).
struct PhantomCylinder {
    glm::dvec2 centreMm{0};
    glm::dvec2 semiAxesMm{1};
    double zMinMm = 0;
    double zMaxMm = 0;
    glm::dvec2 innerSemiAxesMm{0};
};

struct PhantomShape {
    std::variant<PhantomCapsule, PhantomEllipsoid, PhantomCylinder> geometry;
    int16_t hu = 0;

    PhantomShape(PhantomCapsule c, int16_t value) : geometry(c), hu(value) {}
    PhantomShape(PhantomEllipsoid e, int16_t value) : geometry(e), hu(value) {}
    PhantomShape(PhantomCylinder c, int16_t value) : geometry(c), hu(value) {}

    // The shape's z range in mm: a slice outside it has nothing to paint.
    double zMinMm() const {
        if (const auto* c = std::get_if<PhantomCapsule>(&geometry)) {
            return std::min(c->aMm.z, c->bMm.z) - c->radiusMm;
        }
        if (const auto* e = std::get_if<PhantomEllipsoid>(&geometry)) {
            return e->centreMm.z - e->semiAxesMm.z;
        }
        return std::get<PhantomCylinder>(geometry).zMinMm;
    }
    double zMaxMm() const {
        if (const auto* c = std::get_if<PhantomCapsule>(&geometry)) {
            return std::max(c->aMm.z, c->bMm.z) + c->radiusMm;
        }
        if (const auto* e = std::get_if<PhantomEllipsoid>(&geometry)) {
            return e->centreMm.z + e->semiAxesMm.z;
        }
        return std::get<PhantomCylinder>(geometry).zMaxMm;
    }

    // Whether pMm lies inside the shape grown by marginMm (a hollow cylinder counts as solid).
    bool contains(glm::dvec3 pMm, double marginMm = 0) const {
        if (const auto* c = std::get_if<PhantomCapsule>(&geometry)) {
            const glm::dvec3 d = c->bMm - c->aMm;
            const double dd = glm::dot(d, d);
            const double t = dd > 0 ? std::clamp(glm::dot(pMm - c->aMm, d) / dd, 0.0, 1.0) : 0.0;
            const glm::dvec3 e = pMm - (c->aMm + t * d);
            const double r = c->radiusMm + marginMm;
            return glm::dot(e, e) <= r * r;
        }
        if (const auto* el = std::get_if<PhantomEllipsoid>(&geometry)) {
            const glm::dvec3 d = pMm - el->centreMm;
            const double cs = std::cos(el->angleRad);
            const double sn = std::sin(el->angleRad);
            const glm::dvec3 local{cs * d.x + sn * d.y, -sn * d.x + cs * d.y, d.z};
            const glm::dvec3 q = local / (el->semiAxesMm + marginMm);
            return glm::dot(q, q) <= 1.0;
        }
        const auto& cy = std::get<PhantomCylinder>(geometry);
        if (pMm.z < cy.zMinMm - marginMm || pMm.z > cy.zMaxMm + marginMm) {
            return false;
        }
        const glm::dvec2 q = (glm::dvec2(pMm) - cy.centreMm) / (cy.semiAxesMm + marginMm);
        return glm::dot(q, q) <= 1.0;
    }
};

}  // namespace slabcast::volume
