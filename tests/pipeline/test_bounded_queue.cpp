#include <gtest/gtest.h>

#include <thread>

#include "service/runtime/bounded_queue.hpp"

namespace splatmap {
namespace {

TEST(BoundedQueue, DropOldestKeepsTheLatest) {
  BoundedQueue<int> q(2);
  EXPECT_FALSE(q.push_drop_oldest(1));
  EXPECT_FALSE(q.push_drop_oldest(2));
  const std::optional<int> dropped = q.push_drop_oldest(3);
  ASSERT_TRUE(dropped);
  EXPECT_EQ(*dropped, 1);
  EXPECT_EQ(q.pop(), 2);
  EXPECT_EQ(q.pop(), 3);
  EXPECT_FALSE(q.try_pop());
}

TEST(BoundedQueue, PushWaitBlocksUntilRoomAndCloseWakesEveryone) {
  BoundedQueue<int> q(1);
  ASSERT_TRUE(q.push_wait(1));
  std::thread producer([&] { EXPECT_TRUE(q.push_wait(2)); });  // waits for room
  EXPECT_EQ(q.pop(), 1);
  producer.join();
  EXPECT_EQ(q.pop(), 2);
  std::thread consumer([&] { EXPECT_FALSE(q.pop()); });  // woken by close
  q.close();
  consumer.join();
  EXPECT_FALSE(q.push_wait(3));
}

}  // namespace
}  // namespace splatmap
