#include "slabcast/connection/ClientTimer.hpp"

#include <cstring>

#include <libwebsockets.h>

#include "slabcast/connection/ClientContext.hpp"

namespace slabcast::connection {

// lws hands its callback the sul, so the sul comes first and the rest after it.
struct ClientTimer::Impl {
    lws_sorted_usec_list_t sul;
    lws_context* context = nullptr;
    std::function<void()> run;
};

ClientTimer::ClientTimer(ClientContext& context) : mImpl(std::make_unique<Impl>()) {
    std::memset(&mImpl->sul, 0, sizeof mImpl->sul);
    mImpl->context = context.raw();
}

ClientTimer::~ClientTimer() {
    cancel();
}

void ClientTimer::start(std::chrono::microseconds delay, std::function<void()> run) {
    mImpl->run = std::move(run);
    lws_sul_schedule(
        mImpl->context, 0, &mImpl->sul,
        [](lws_sorted_usec_list_t* sul) {
            // Moved out first: the function may start this timer again.
            auto* impl = reinterpret_cast<Impl*>(sul);
            auto due = std::move(impl->run);
            impl->run = nullptr;
            if (due) {
                due();
            }
            // lws runs due timers before it waits, and the wait would not end for what this one
            // changed: end it, so that the service() this ran in returns and its caller looks again.
            lws_cancel_service(impl->context);
        },
        delay.count() > 0 ? static_cast<lws_usec_t>(delay.count()) : 1);
}

void ClientTimer::cancel() {
    lws_sul_cancel(&mImpl->sul);
    mImpl->run = nullptr;
}

}  // namespace slabcast::connection
