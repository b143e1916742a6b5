// slabcast-render: see app/RenderCommand.hpp.
#include "app-render/RenderCommand.hpp"

int main(int argc, char** argv) {
    return slabcast::app::runRenderCommand(argc, argv);
}
