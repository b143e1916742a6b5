#pragma once
// Turns what libwebsockets says about a failed or closed connection into a sentence a reader can act
// on (a refused token, nothing listening, a TLS problem). Pure; any thread.

#include <string>

#include "StreamClient.hpp"

namespace slabcast::viewer {

std::string describeConnectionFailure(const std::string& lwsReason, const StreamClient::Options& options);

}  // namespace slabcast::viewer
