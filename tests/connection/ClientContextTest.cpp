// The context's own machinery without a server (client/connection ClientContext, ClientTimer,
// ServiceThread): work posted from another thread runs on the service thread in order, and timers
// run in the order of their delays, replaced or cancelled as asked.

#include <future>
#include <mutex>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ConnectionTestSupport.hpp"
#include "slabcast/connection/ServiceThread.hpp"

namespace slabcast::connection {
namespace {

using namespace std::chrono_literals;

// Each test's own context, serviced on the test's thread unless the test starts a ServiceThread.
class ClientContextTest : public ::testing::Test {
  protected:
    void SetUp() override { ASSERT_TRUE(context); }

    std::unique_ptr<ClientContext> context = makeContext();
    std::vector<char> ran;  // the timers that ran, in order
};

TEST_F(ClientContextTest, PostedWorkRunsOnTheServiceThreadInOrder) {
    ServiceThread thread(*context);
    thread.start();
    std::mutex mutex;
    std::vector<int> order;
    std::vector<std::thread::id> threads;
    std::promise<void> last;
    for (int i = 0; i < 3; ++i) {
        context->post([&, i] {
            std::lock_guard lock(mutex);
            order.push_back(i);
            threads.push_back(std::this_thread::get_id());
            if (i == 2) {
                last.set_value();
            }
        });
    }
    ASSERT_EQ(last.get_future().wait_for(10s), std::future_status::ready);
    thread.stop();
    EXPECT_EQ(order, (std::vector<int>{0, 1, 2}));
    for (const auto& id : threads) {
        EXPECT_NE(id, std::this_thread::get_id());
        EXPECT_EQ(id, threads.front());
    }
}

TEST_F(ClientContextTest, TimersRunInTheOrderOfTheirDelays) {
    ClientTimer a(*context);
    ClientTimer b(*context);
    ClientTimer c(*context);
    a.start(60ms, [&] { ran.push_back('a'); });
    b.start(10ms, [&] { ran.push_back('b'); });
    c.start(30ms, [&] { ran.push_back('c'); });
    c.cancel();
    ASSERT_TRUE(serviceUntil(
        *context, [&] { return ran.size() == 2; }, 10s));
    EXPECT_EQ(ran, (std::vector<char>{'b', 'a'}));
}

TEST_F(ClientContextTest, StartingATimerAgainReplacesWhatWasPending) {
    ClientTimer timer(*context);
    ClientTimer later(*context);
    timer.start(10ms, [&] { ran.push_back('x'); });
    timer.start(20ms, [&] { ran.push_back('y'); });
    // A timer may start itself again from its own function.
    int rounds = 0;
    ClientTimer again(*context);
    std::function<void()> tickAgain = [&] {
        if (++rounds < 3) {
            again.start(1ms, tickAgain);
        }
    };
    again.start(1ms, tickAgain);
    later.start(80ms, [&] { ran.push_back('z'); });
    ASSERT_TRUE(serviceUntil(
        *context, [&] { return !ran.empty() && ran.back() == 'z'; }, 10s));
    EXPECT_EQ(ran, (std::vector<char>{'y', 'z'}));
    EXPECT_EQ(rounds, 3);
}

}  // namespace
}  // namespace slabcast::connection
