#include "StereoPresenter.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "GlProgramBuilder.hpp"
#include "GlTexture.hpp"
#include "slabcast_viewer_shaders.hpp"

namespace slabcast::viewer {

namespace {

struct Masks {
    float left[3];
    float right[3];
};

Masks masksFor(AnaglyphMask mask) {
    switch (mask) {
        case AnaglyphMask::GreenMagenta:
            return {{0, 1, 0}, {1, 0, 1}};
        case AnaglyphMask::AmberBlue:
            return {{1, 1, 0}, {0, 0, 1}};
        case AnaglyphMask::RedCyan:
        default:
            return {{1, 0, 0}, {0, 1, 1}};
    }
}

}  // namespace

proto::Result<std::unique_ptr<StereoPresenter>> StereoPresenter::create(const GlApi& gl) {
    std::unique_ptr<StereoPresenter> p(new StereoPresenter(gl));
    auto program = buildProgram(gl, "present_fullscreen.vert", shaders::present_fullscreen_vert,
                                "present_stereo.frag", shaders::present_stereo_frag);
    if (!program) {
        return program.error();
    }
    p->mProgram = program.value();
    gl.GenVertexArrays(1, &p->mVao);
    for (GLuint& t : p->mTextures) {
        t = newClampedTexture(gl, GL_LINEAR);
    }
    gl.UseProgram(p->mProgram);
    gl.Uniform1i(gl.GetUniformLocation(p->mProgram, "uLeft"), 0);
    gl.Uniform1i(gl.GetUniformLocation(p->mProgram, "uRight"), 1);
    return p;
}

StereoPresenter::~StereoPresenter() {
    mGl.DeleteTextures(2, mTextures);
    mGl.DeleteVertexArrays(1, &mVao);
    mGl.DeleteProgram(mProgram);
}

void StereoPresenter::upload(const payload::StereoPair& pair) {
    const payload::GreyImage* eyes[2] = {&pair.left, &pair.right};
    mGl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    std::vector<uint8_t> bytes;
    for (int i = 0; i < 2; ++i) {
        const auto& image = *eyes[i];
        mGl.BindTexture(GL_TEXTURE_2D, mTextures[i]);
        if (image.bits == 16) {
            mGl.TexImage2D(GL_TEXTURE_2D, 0, GL_R16, image.width, image.height, 0, GL_RED, GL_UNSIGNED_SHORT,
                           image.pixels.data());
        } else {
            bytes.assign(image.pixels.begin(), image.pixels.end());
            mGl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, image.width, image.height, 0, GL_RED, GL_UNSIGNED_BYTE,
                           bytes.data());
        }
    }
    mWidth = pair.left.width;
    mHeight = pair.left.height;
}

void StereoPresenter::drawArea(ShaderMode mode, bool swapEyes, AnaglyphMask mask, int x, int y, int w, int h,
                               int aspectW, int aspectH) {
    // Fit the image into aspectW x aspectH keeping its aspect, then squeeze that into the viewport.
    const double s = std::min(static_cast<double>(aspectW) / mWidth, static_cast<double>(aspectH) / mHeight);
    const double fitW = std::floor(mWidth * s);
    const double fitH = std::floor(mHeight * s);
    const double sx = static_cast<double>(w) / aspectW;
    const double sy = static_cast<double>(h) / aspectH;
    const double rx = std::floor((aspectW - fitW) / 2) * sx;
    const double ry = std::floor((aspectH - fitH) / 2) * sy;
    mGl.Viewport(x, y, w, h);
    mGl.Uniform1i(mGl.GetUniformLocation(mProgram, "uMode"), static_cast<int>(mode));
    mGl.Uniform2f(mGl.GetUniformLocation(mProgram, "uOrigin"), static_cast<float>(x), static_cast<float>(y));
    mGl.Uniform2f(mGl.GetUniformLocation(mProgram, "uViewport"), static_cast<float>(w),
                  static_cast<float>(h));
    mGl.Uniform4f(mGl.GetUniformLocation(mProgram, "uRect"), static_cast<float>(rx), static_cast<float>(ry),
                  static_cast<float>(fitW * sx), static_cast<float>(fitH * sy));
    const Masks m = masksFor(mask);
    mGl.Uniform3f(mGl.GetUniformLocation(mProgram, "uLeftMask"), m.left[0], m.left[1], m.left[2]);
    mGl.Uniform3f(mGl.GetUniformLocation(mProgram, "uRightMask"), m.right[0], m.right[1], m.right[2]);
    mGl.ActiveTexture(GL_TEXTURE0);
    mGl.BindTexture(GL_TEXTURE_2D, mTextures[swapEyes ? 1 : 0]);
    mGl.ActiveTexture(GL_TEXTURE1);
    mGl.BindTexture(GL_TEXTURE_2D, mTextures[swapEyes ? 0 : 1]);
    mGl.DrawArrays(GL_TRIANGLES, 0, 3);
}

StereoPresenter::ShaderMode StereoPresenter::wholeFrameShader(StereoMode mode) {
    constexpr std::pair<StereoMode, ShaderMode> SHADERS[] = {
        {StereoMode::Anaglyph, ShaderMode::Anaglyph},
        {StereoMode::RowInterlaced, ShaderMode::Rows},
        {StereoMode::ColumnInterlaced, ShaderMode::Columns},
        {StereoMode::Checkerboard, ShaderMode::Checkerboard},
        {StereoMode::LeftOnly, ShaderMode::Left},
        {StereoMode::RightOnly, ShaderMode::Right},
    };
    for (const auto& [m, shader] : SHADERS) {
        if (m == mode) {
            return shader;
        }
    }
    return ShaderMode::Left;
}

void StereoPresenter::draw(StereoMode mode, bool swapEyes, AnaglyphMask mask, int fbWidth, int fbHeight,
                           bool stereoContext) {
    mGl.DrawBuffer(stereoContext ? GL_BACK_LEFT : GL_BACK);
    mGl.ClearColor(0, 0, 0, 1);
    mGl.Clear(GL_COLOR_BUFFER_BIT);
    if (stereoContext) {
        mGl.DrawBuffer(GL_BACK_RIGHT);
        mGl.Clear(GL_COLOR_BUFFER_BIT);
        mGl.DrawBuffer(GL_BACK_LEFT);
    }
    if (!hasPair() || fbWidth <= 0 || fbHeight <= 0) {
        return;
    }
    mGl.UseProgram(mProgram);
    mGl.BindVertexArray(mVao);
    const int W = fbWidth;
    const int H = fbHeight;
    const auto whole = [&](ShaderMode shader) { drawArea(shader, swapEyes, mask, 0, 0, W, H, W, H); };
    switch (mode) {
        case StereoMode::QuadBuffer:
            whole(ShaderMode::Left);
            if (stereoContext) {
                mGl.DrawBuffer(GL_BACK_RIGHT);
                whole(ShaderMode::Right);
                mGl.DrawBuffer(GL_BACK_LEFT);
            }
            break;
        case StereoMode::SideBySide:
            drawArea(ShaderMode::Left, swapEyes, mask, 0, 0, W / 2, H, W, H);
            drawArea(ShaderMode::Right, swapEyes, mask, W / 2, 0, W - W / 2, H, W, H);
            break;
        case StereoMode::TopBottom:  // left on top; GL's y runs up
            drawArea(ShaderMode::Left, swapEyes, mask, 0, H - H / 2, W, H / 2, W, H);
            drawArea(ShaderMode::Right, swapEyes, mask, 0, 0, W, H - H / 2, W, H);
            break;
        case StereoMode::Anaglyph:
        case StereoMode::RowInterlaced:
        case StereoMode::ColumnInterlaced:
        case StereoMode::Checkerboard:
        case StereoMode::LeftOnly:
        case StereoMode::RightOnly:
            whole(wholeFrameShader(mode));
            break;
    }
    mGl.Viewport(0, 0, W, H);
}

}  // namespace slabcast::viewer
