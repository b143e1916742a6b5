#include "ServerCommand.hpp"

int main(int argc, char** argv) {
    return slabcast::server::runServerCommand(argc, argv);
}
