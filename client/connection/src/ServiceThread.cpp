#include "slabcast/connection/ServiceThread.hpp"

#include "slabcast/connection/ClientContext.hpp"

namespace slabcast::connection {

ServiceThread::~ServiceThread() {
    stop();
}

void ServiceThread::start() {
    mStop = false;
    mThread = std::thread([this] {
        while (!mStop.load()) {
            if (mContext.service() < 0) {
                return;
            }
        }
    });
}

void ServiceThread::stop() {
    mStop = true;
    if (mThread.joinable()) {
        mContext.wake();
        mThread.join();
    }
}

}  // namespace slabcast::connection
