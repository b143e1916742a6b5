#pragma once
// What a session's TCP socket says about its link, for LinkEstimator: SIOCOUTQ and SIOCOUTQNSD
// (ioctl) and TCP_INFO (getsockopt). The only file that makes these calls. Any thread, but
// StreamServer calls it on the lws service thread for its own sessions' sockets.

#include "net/LinkEstimator.hpp"

namespace slabcast::net {

// The socket's counters now; a call that fails (not a TCP socket) leaves its fields 0.
LinkEstimator::Sample probeSocket(int fd);

}  // namespace slabcast::net
