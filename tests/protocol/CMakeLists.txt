# Protocol conformance tests: the vectors through the C++ and the JavaScript codecs.
