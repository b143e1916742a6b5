#include "net/SocketProbe.hpp"

#include <linux/sockios.h>
#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/ioctl.h>
#include <sys/socket.h>

#include <algorithm>
#include <limits>

namespace slabcast::net {

LinkEstimator::Sample probeSocket(int fd) {
    LinkEstimator::Sample s;
    s.at = LinkEstimator::Clock::now();
    if (fd < 0) {
        return s;
    }
    int bytes = 0;
    if (ioctl(fd, SIOCOUTQ, &bytes) == 0 && bytes > 0) {
        s.queuedBytes = static_cast<uint64_t>(bytes);
    }
    bytes = 0;
    if (ioctl(fd, SIOCOUTQNSD, &bytes) == 0 && bytes > 0) {
        s.unsentBytes = static_cast<uint64_t>(bytes);
    }
    tcp_info info{};
    socklen_t size = sizeof info;
    if (getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &size) == 0 &&
        size >= offsetof(tcp_info, tcpi_bytes_acked) + sizeof info.tcpi_bytes_acked) {
        s.bytesAcked = info.tcpi_bytes_acked;
        s.rttUs = info.tcpi_rtt;
        s.minRttUs =
            size >= offsetof(tcp_info, tcpi_min_rtt) + sizeof info.tcpi_min_rtt ? info.tcpi_min_rtt : 0;
        s.rwndLimitedUs = size >= offsetof(tcp_info, tcpi_rwnd_limited) + sizeof info.tcpi_rwnd_limited
                              ? info.tcpi_rwnd_limited
                              : 0;
    }
    return s;
}

bool setPacingRate(int fd, double bytesPerSecond) {
    if (fd < 0) {
        return false;
    }
    // The 32-bit form every kernel takes; ~0U is "no cap".
    constexpr double MAX = std::numeric_limits<unsigned>::max() - 1.0;
    const unsigned rate = bytesPerSecond > 0 ? static_cast<unsigned>(std::clamp(bytesPerSecond, 1.0, MAX))
                                             : std::numeric_limits<unsigned>::max();
    return setsockopt(fd, SOL_SOCKET, SO_MAX_PACING_RATE, &rate, sizeof rate) == 0;
}

}  // namespace slabcast::net
