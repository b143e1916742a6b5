#pragma once
// What a session's TCP socket says about its link, for LinkEstimator: SIOCOUTQ and SIOCOUTQNSD
// (ioctl) and TCP_INFO (getsockopt); and the one thing the server tells it: the pacing rate
// (SO_MAX_PACING_RATE). The only file that makes these calls. Any thread, but StreamServer calls it
// on the lws service thread for its own sessions' sockets.

#include "net/LinkEstimator.hpp"

namespace slabcast::net {

// The socket's counters now; a call that fails (not a TCP socket) leaves its fields 0.
LinkEstimator::Sample probeSocket(int fd);

// TCP sends at most this many bytes a second on the socket, spread evenly (the kernel's own pacing:
// Linux 4.13 and later, whatever the congestion control); 0 lifts the cap. False if refused.
bool setPacingRate(int fd, double bytesPerSecond);

}  // namespace slabcast::net
