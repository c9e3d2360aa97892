/* queue.c: the bounded single-producer/single-consumer ring between a source thread and the
 * processing thread. head and tail only grow (wrapping size_t), the slot is index & mask; the
 * producer publishes a slot with a release store of head and the consumer frees it with a
 * release store of tail, so a slot's bytes are never read and written at the same time. */
#include "queue.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <unistd.h>

int wimd_queue_init(struct wimd_queue *q, size_t n_slots, size_t slot_size, int with_eventfd)
{
	memset(q, 0, sizeof(*q));
	q->efd = -1;
	if (n_slots < 2 || (n_slots & (n_slots - 1)) != 0 || slot_size == 0)
		return -EINVAL;
	if (n_slots > SIZE_MAX / slot_size)
		return -EOVERFLOW;
	/* untouched slots cost address space only: pages become resident as frames fill them */
	q->slots = malloc(n_slots * slot_size);
	if (!q->slots)
		return -ENOMEM;
	int e = -ENOMEM;
	q->lengths = calloc(n_slots, sizeof(*q->lengths));
	if (!q->lengths)
		goto free_slots;
	q->stamps = calloc(n_slots, sizeof(*q->stamps));
	if (!q->stamps)
		goto free_lengths;
	if (with_eventfd) {
		q->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
		if (q->efd < 0) {
			e = -errno;
			goto free_stamps;
		}
	}
	q->slot_size = slot_size;
	q->n_slots = n_slots;
	atomic_init(&q->head, 0);
	atomic_init(&q->tail, 0);
	atomic_init(&q->pushed, 0);
	atomic_init(&q->dropped, 0);
	atomic_init(&q->popped, 0);
	return 0;

free_stamps:
	free(q->stamps);
	q->stamps = NULL;
free_lengths:
	free(q->lengths);
	q->lengths = NULL;
free_slots:
	free(q->slots);
	q->slots = NULL;
	return e;
}

void wimd_queue_destroy(struct wimd_queue *q)
{
	if (!q)
		return;
	if (q->efd >= 0)
		close(q->efd);
	q->efd = -1;
	free(q->slots);
	free(q->lengths);
	free(q->stamps);
	q->slots = NULL;
	q->lengths = NULL;
	q->stamps = NULL;
}

void *wimd_queue_reserve(struct wimd_queue *q)
{
	size_t head = atomic_load_explicit(&q->head, memory_order_relaxed);
	size_t tail = atomic_load_explicit(&q->tail, memory_order_acquire);
	if (head - tail >= q->n_slots)
		return NULL;
	return q->slots + (head & (q->n_slots - 1)) * q->slot_size;
}

void wimd_queue_commit(struct wimd_queue *q, size_t len)
{
	wimd_queue_commit_at(q, len, 0);
}

void wimd_queue_commit_at(struct wimd_queue *q, size_t len, int64_t rx_ns)
{
	size_t head = atomic_load_explicit(&q->head, memory_order_relaxed);
	q->lengths[head & (q->n_slots - 1)] = len;
	q->stamps[head & (q->n_slots - 1)] = rx_ns;
	atomic_store_explicit(&q->head, head + 1, memory_order_release);
	atomic_fetch_add_explicit(&q->pushed, 1, memory_order_relaxed);
	if (q->efd >= 0) {
		/* signalled on every push: checking "was empty" first would need a full fence on
		 * both sides to be race-free, and a frame rate of tens per second makes the syscall
		 * free in comparison; EAGAIN only means the counter is already huge */
		uint64_t one = 1;
		ssize_t w = write(q->efd, &one, sizeof(one));
		(void)w;
	}
}

int wimd_queue_push(struct wimd_queue *q, const void *data, size_t len)
{
	if (len > q->slot_size)
		return -E2BIG;
	void *slot = wimd_queue_reserve(q);
	if (!slot) {
		atomic_fetch_add_explicit(&q->dropped, 1, memory_order_relaxed);
		return -ENOSPC;
	}
	memcpy(slot, data, len);
	wimd_queue_commit(q, len);
	return 0;
}

const void *wimd_queue_peek(struct wimd_queue *q, size_t *ret_len)
{
	size_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
	size_t head = atomic_load_explicit(&q->head, memory_order_acquire);
	if (head == tail)
		return NULL;
	size_t i = tail & (q->n_slots - 1);
	if (ret_len)
		*ret_len = q->lengths[i];
	return q->slots + i * q->slot_size;
}

void wimd_queue_release(struct wimd_queue *q)
{
	size_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
	atomic_store_explicit(&q->tail, tail + 1, memory_order_release);
	atomic_fetch_add_explicit(&q->popped, 1, memory_order_relaxed);
}

int64_t wimd_queue_stamp(const struct wimd_queue *q)
{
	size_t tail = atomic_load_explicit(&q->tail, memory_order_relaxed);
	return q->stamps[tail & (q->n_slots - 1)];
}

size_t wimd_queue_depth(const struct wimd_queue *q)
{
	size_t head = atomic_load_explicit(&q->head, memory_order_acquire);
	size_t tail = atomic_load_explicit(&q->tail, memory_order_acquire);
	return head - tail;
}

void wimd_queue_drain_event(struct wimd_queue *q)
{
	if (q->efd < 0)
		return;
	uint64_t v;
	ssize_t r = read(q->efd, &v, sizeof(v));
	(void)r;
}
