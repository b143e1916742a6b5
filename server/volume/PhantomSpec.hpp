#pragma once
// The built-in phantom's source strings: "phantom" (the default 512 x 512 x 100), "phantom:NXxNYxNZ"
// "phantom:NXxNYxNZ:SEED" and "phantom:NXxNYxNZ:SEED:NOISE". Each size is 1..MAX_PHANTOM_DIM; the seed
// is a decimal uint32; NOISE is white (the default), kernel (a reconstruction kernel's in-plane
// correlation, PhantomNoise) or none.

#include <string>

#include "slabcast/proto/Result.hpp"
#include "volume/ChestPhantom.hpp"

namespace slabcast::volume {

inline constexpr int MAX_PHANTOM_DIM = 2048;

// True when source names the phantom at all (so a malformed spec gets the phantom's error message).
bool isPhantomSource(const std::string& source);

// The phantom options a spec asks for, or OutOfRange / BadField naming the spec and what is wrong.
proto::Result<PhantomOptions> parsePhantomSpec(const std::string& source);

}  // namespace slabcast::volume
