/* test_queue.c: the SPSC queue between wimd's threads: order, bounds (a full queue drops and
 * counts, never blocks), oversize items, wrap-around, the eventfd wake-up, receive stamps
 * travelling with their items, and a two-thread
 * run in which every item arrives intact and in order or is counted as dropped. */
#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "queue.h"

static void test_init_rejects_bad_sizes(void **state)
{
	struct wimd_queue q;
	assert_int_equal(wimd_queue_init(&q, 3, 16, 0), -EINVAL);
	assert_int_equal(wimd_queue_init(&q, 0, 16, 0), -EINVAL);
	assert_int_equal(wimd_queue_init(&q, 4, 0, 0), -EINVAL);
}

static void test_order_full_and_wrap(void **state)
{
	struct wimd_queue q;
	assert_int_equal(wimd_queue_init(&q, 4, 8, 0), 0);
	assert_null(wimd_queue_peek(&q, NULL));
	uint8_t big[9] = { 0 };
	assert_int_equal(wimd_queue_push(&q, big, sizeof(big)), -E2BIG);
	for (int round = 0; round < 5; round++) { /* 5 x 4 items: the indices wrap several times */
		for (uint32_t i = 0; i < 4; i++) {
			uint32_t v = (uint32_t)round * 100 + i;
			assert_int_equal(wimd_queue_push(&q, &v, sizeof(v)), 0);
		}
		uint32_t extra = 999;
		assert_int_equal(wimd_queue_push(&q, &extra, sizeof(extra)), -ENOSPC);
		assert_null(wimd_queue_reserve(&q));
		assert_int_equal(wimd_queue_depth(&q), 4);
		for (uint32_t i = 0; i < 4; i++) {
			size_t len = 0;
			const uint32_t *p = wimd_queue_peek(&q, &len);
			assert_non_null(p);
			assert_int_equal(len, sizeof(uint32_t));
			assert_int_equal(*p, (uint32_t)round * 100 + i);
			wimd_queue_release(&q);
		}
		assert_null(wimd_queue_peek(&q, NULL));
	}
	assert_int_equal(atomic_load(&q.pushed), 20);
	assert_int_equal(atomic_load(&q.popped), 20);
	assert_int_equal(atomic_load(&q.dropped), 5);
	wimd_queue_destroy(&q);
}

static void test_eventfd_wakes(void **state)
{
	struct wimd_queue q;
	assert_int_equal(wimd_queue_init(&q, 8, 4, 1), 0);
	assert_true(q.efd >= 0);
	struct pollfd pfd = { .fd = q.efd, .events = POLLIN };
	assert_int_equal(poll(&pfd, 1, 0), 0);
	uint32_t v = 7;
	uint8_t *slot = wimd_queue_reserve(&q);
	assert_non_null(slot);
	memcpy(slot, &v, sizeof(v));
	wimd_queue_commit(&q, sizeof(v));
	assert_int_equal(poll(&pfd, 1, 0), 1);
	wimd_queue_drain_event(&q);
	assert_int_equal(poll(&pfd, 1, 0), 0);
	size_t len;
	const uint32_t *p = wimd_queue_peek(&q, &len);
	assert_non_null(p);
	assert_int_equal(*p, 7);
	wimd_queue_destroy(&q);
}

static void test_stamps(void **state)
{
	/* each slot carries its producer's receive time to the consumer; plain commits carry 0 */
	struct wimd_queue q;
	assert_int_equal(wimd_queue_init(&q, 4, 4, 0), 0);
	for (int round = 0; round < 3; round++) {
		for (int i = 0; i < 3; i++) {
			assert_non_null(wimd_queue_reserve(&q));
			wimd_queue_commit_at(&q, 4, INT64_C(1000000000000) * (round + 1) + i);
		}
		assert_int_equal(wimd_queue_push(&q, "abc", 4), 0);
		for (int i = 0; i < 3; i++) {
			assert_non_null(wimd_queue_peek(&q, NULL));
			assert_int_equal(wimd_queue_stamp(&q), INT64_C(1000000000000) * (round + 1) + i);
			wimd_queue_release(&q);
		}
		assert_non_null(wimd_queue_peek(&q, NULL));
		assert_int_equal(wimd_queue_stamp(&q), 0);
		wimd_queue_release(&q);
	}
	wimd_queue_destroy(&q);
}

#define N_ITEMS 200000u
#define ITEM_WORDS 16

struct run {
	struct wimd_queue q;
	uint64_t sent;
};

static void *producer(void *arg)
{
	struct run *r = arg;
	for (uint32_t i = 0; i < N_ITEMS; i++) {
		uint32_t item[ITEM_WORDS];
		for (int k = 0; k < ITEM_WORDS; k++)
			item[k] = i * 31u + (uint32_t)k;
		/* variable lengths: the length travels with the slot */
		size_t len = sizeof(uint32_t) * (size_t)(1 + i % ITEM_WORDS);
		if (wimd_queue_push(&r->q, item, len) == 0)
			r->sent++;
	}
	return NULL;
}

static void test_two_threads(void **state)
{
	struct run r = { 0 };
	assert_int_equal(wimd_queue_init(&r.q, 64, sizeof(uint32_t) * ITEM_WORDS, 1), 0);
	pthread_t t;
	assert_int_equal(pthread_create(&t, NULL, producer, &r), 0);
	uint64_t got = 0;
	int64_t last = -1;
	int done = 0;
	while (!done) {
		struct pollfd pfd = { .fd = r.q.efd, .events = POLLIN };
		poll(&pfd, 1, 10);
		wimd_queue_drain_event(&r.q);
		const uint32_t *p;
		size_t len;
		while ((p = wimd_queue_peek(&r.q, &len))) {
			uint32_t i = p[0] / 31u;
			assert_true((int64_t)i > last); /* in order; gaps only where dropped */
			assert_int_equal(len, sizeof(uint32_t) * (size_t)(1 + i % ITEM_WORDS));
			for (size_t k = 0; k < len / sizeof(uint32_t); k++)
				assert_int_equal(p[k], i * 31u + (uint32_t)k);
			last = i;
			got++;
			wimd_queue_release(&r.q);
		}
		done = atomic_load(&r.q.pushed) + atomic_load(&r.q.dropped) == N_ITEMS &&
		       wimd_queue_depth(&r.q) == 0;
	}
	pthread_join(t, NULL);
	assert_int_equal(got, r.sent);
	assert_int_equal(atomic_load(&r.q.pushed) + atomic_load(&r.q.dropped), N_ITEMS);
	assert_int_equal(atomic_load(&r.q.popped), got);
	wimd_queue_destroy(&r.q);
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(test_init_rejects_bad_sizes),
		cmocka_unit_test(test_order_full_and_wrap),
		cmocka_unit_test(test_eventfd_wakes),
		cmocka_unit_test(test_stamps),
		cmocka_unit_test(test_two_threads),
	};
	return cmocka_run_group_tests(tests, NULL, NULL);
}
