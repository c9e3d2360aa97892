/* queue.h: bounded single-producer/single-consumer queues between wimd's threads: fixed-size
 * slots allocated once, C11 atomics, no locks; the producer never blocks (a full queue drops
 * the new item and counts it) and the consumer can wait on an eventfd. */
#ifndef WIMD_QUEUE_H
#define WIMD_QUEUE_H

#include <stdatomic.h>
#include <stddef.h>
#include <stdint.h>

struct wimd_queue {
	size_t slot_size, n_slots; /* n_slots is a power of two */
	uint8_t *slots;
	size_t *lengths;
	int64_t *stamps; /* per slot: when the producer received the item (wimd_queue_commit_at) */
	_Atomic size_t head; /* next slot to write (producer) */
	_Atomic size_t tail; /* next slot to read (consumer) */
	_Atomic uint64_t pushed, dropped, popped;
	int efd; /* eventfd signalled on push; -1 if none */
};

int wimd_queue_init(struct wimd_queue *q, size_t n_slots, size_t slot_size, int with_eventfd);
void wimd_queue_destroy(struct wimd_queue *q);
/* Copy len bytes into the next slot; -ENOSPC (counted in dropped) when full, -E2BIG if len
 * exceeds the slot size. Never blocks. */
int wimd_queue_push(struct wimd_queue *q, const void *data, size_t len);
/* Two-step push without a copy: reserve a slot, fill it, commit it. */
void *wimd_queue_reserve(struct wimd_queue *q);
void wimd_queue_commit(struct wimd_queue *q, size_t len);
/* The same with the time the item was received (CLOCK_REALTIME ns; commit stores 0): the
 * consumer reads it back with wimd_queue_stamp, e.g. to measure latency. */
void wimd_queue_commit_at(struct wimd_queue *q, size_t len, int64_t rx_ns);
/* Peek at the oldest item (NULL if empty), then release it. */
const void *wimd_queue_peek(struct wimd_queue *q, size_t *ret_len);
void wimd_queue_release(struct wimd_queue *q);
/* The receive time of the item wimd_queue_peek returned (0 if not given). */
int64_t wimd_queue_stamp(const struct wimd_queue *q);
size_t wimd_queue_depth(const struct wimd_queue *q);
/* Clear the eventfd after waking up. */
void wimd_queue_drain_event(struct wimd_queue *q);

#endif
