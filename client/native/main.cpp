// slabcast-view: the native stereo viewer. See ViewerCommand.hpp.
#include "ViewerCommand.hpp"

int main(int argc, char** argv) {
    return slabcast::viewer::runViewerCommand(argc, argv);
}
