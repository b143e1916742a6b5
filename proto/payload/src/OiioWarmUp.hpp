#pragma once
// OpenImageIO's first use, done once a process before any two threads can meet in it.
//
// OpenImageIO builds some of its tables on a format's first use: the metadata tag maps a JPEG
// reader and writer look EXIF names up in are function-local statics of an uninstrumented library.
// The server encodes and decodes on more than one thread (each worker's encode thread, and its
// render thread for an idle calibration's pair, IdleCalibrator::measure). The CI's TSan stage
// saw one thread's first JPEG construct such a map while another's looked a tag up (SoakTest; TSan
// halted the server). So warmUpOiio() writes and reads back one tiny JPEG and PNG (8 and 16 bits)
// under a once flag, and every OpenImageIO encode and decode of a pair comes after a call to it:
// ImageEncoder's constructor (an encode thread's, when it starts, so that no pair waits for it)
// and ImageDecoder::decode call it. The tables are built by then, and each later use happens
// after it.

namespace slabcast::payload {

void warmUpOiio();

}  // namespace slabcast::payload
