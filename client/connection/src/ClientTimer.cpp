#include "slabcast/connection/ClientTimer.hpp"

#include <cstring>
#include <type_traits>

#include <libwebsockets.h>

#include "slabcast/connection/ClientContext.hpp"

namespace slabcast::connection {

// lws hands its callback the sul, so the sul comes first (a standard-layout struct: its address is
// the struct's) and the owner after it.
struct ClientTimer::Impl {
    lws_sorted_usec_list_t sul;
    ClientTimer* owner = nullptr;
    lws_context* context = nullptr;
};

ClientTimer::ClientTimer(ClientContext& context) : mImpl(std::make_unique<Impl>()) {
    static_assert(std::is_standard_layout_v<Impl>, "lws hands back the sul: it must be the struct's address");
    std::memset(&mImpl->sul, 0, sizeof mImpl->sul);
    mImpl->owner = this;
    mImpl->context = context.raw();
}

ClientTimer::~ClientTimer() {
    cancel();
}

void ClientTimer::start(std::chrono::microseconds delay, std::function<void()> run) {
    mRun = std::move(run);
    lws_sul_schedule(
        mImpl->context, 0, &mImpl->sul,
        [](lws_sorted_usec_list_t* sul) {
            auto* impl = reinterpret_cast<Impl*>(sul);
            lws_context* context = impl->context;  // the function may even destroy the timer
            // Moved out first: the function may start this timer again.
            auto due = std::move(impl->owner->mRun);
            impl->owner->mRun = nullptr;
            if (due) {
                due();
            }
            // lws runs due timers before it waits, and the wait would not end for what this one
            // changed: end it, so that the service() this ran in returns and its caller looks again.
            lws_cancel_service(context);
        },
        delay.count() > 0 ? static_cast<lws_usec_t>(delay.count()) : 1);
}

void ClientTimer::cancel() {
    lws_sul_cancel(&mImpl->sul);
    mRun = nullptr;
}

}  // namespace slabcast::connection
