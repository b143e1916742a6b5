#include "Gnuplot.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace slabcast::bench {

namespace {

std::string quoted(const std::filesystem::path& p) {
    return "'" + p.string() + "'";
}

std::string readAll(const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace

proto::Result<void> plotWithGnuplot(const std::filesystem::path& png, const std::string& script) {
    using proto::ErrorCode;
    if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
        return proto::makeError(
            ErrorCode::Unsupported,
            "gnuplot is not installed (apt-get install gnuplot-nox, or run deploy/install-deps.sh)");
    }
    std::filesystem::path gp = png;
    gp.replace_extension(".gp");
    std::filesystem::path log = png;
    log.replace_extension(".gnuplot.log");
    std::error_code ec;
    std::filesystem::remove(png, ec);
    {
        std::ofstream out(gp);
        // pngcairo draws anti-aliased text; Debian's gnuplot-nox has it. The gd "png" terminal is the
        // fallback.
        out << "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) { set terminal pngcairo size 1100,700 "
               "noenhanced } "
               "else { set terminal png size 1100,700 noenhanced }\n";
        out << "set output " << quoted(png) << "\n" << script << "\nunset output\n";
        if (!out) {
            return proto::makeError(ErrorCode::IoError, "cannot write " + gp.string());
        }
    }
    const std::string command = "gnuplot " + quoted(gp) + " >" + quoted(log) + " 2>&1";
    if (std::system(command.c_str()) != 0) {
        return proto::makeError(ErrorCode::Internal,
                                "gnuplot failed on " + gp.string() + ": " + readAll(log));
    }
    if (!std::filesystem::exists(png) || std::filesystem::file_size(png) == 0) {
        return proto::makeError(ErrorCode::Internal,
                                "gnuplot wrote no " + png.string() + ": " + readAll(log));
    }
    return {};
}

}  // namespace slabcast::bench
