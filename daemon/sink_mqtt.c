/* sink_mqtt.c: the MQTT publisher (sink_mqtt.h). One thread owns the libmosquitto client and
 * runs its own poll loop (socket + an eventfd the callers kick), so that every libmosquitto call
 * happens on that thread. A lost connection destroys the client; the next one starts clean and
 * the records still unacknowledged are published again from our bounded list, with new mids. */
#include "sink_mqtt.h"

#include <errno.h>
#include <jansson.h>
#include <mosquitto.h>
#include <poll.h>
#include <stdarg.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#include "log.h"

#define COPY_STR(dst, src) snprintf((dst), sizeof(dst), "%s", (src))
#define REFILL_REPEAT_NS (5 * WIM_NS_PER_S)

enum entry_state { E_FREE = 0, E_QUEUED, E_INFLIGHT };

/* A record not acknowledged yet. Entries live in one array allocated at create and are chained
 * oldest first; the payload is the record's JSON (malloc'd, freed on acknowledgement or drop). */
struct entry {
	int prev, next;
	enum entry_state state;
	bool sent_before; /* published on an earlier connection: the next send is a republication */
	int mid;
	int lane;
	char record_id[WIM_RECORD_ID_LEN];
	char *payload;
	size_t len;
};

/* What the status message reports of the daemon (the latest ops->health). */
struct status_snapshot {
	bool have;
	char state[16];
	char alarm[128];
	uint64_t vehicles, records_archived, records_dropped, archive_backlog;
};

struct mqtt_sink {
	struct wimd_sink base;
	struct wim_mqtt_cfg cfg;
	char station[64];
	char client_id[80];
	char topic_prefix[64];
	char status_topic[192];
	char *will_payload;
	double status_interval_s;
	struct wimd_mqtt_hooks hooks;

	pthread_t thread;
	bool thread_started;
	atomic_bool stop;
	int efd;

	/* everything below is guarded by lock (recursive: libmosquitto may call on_publish from
	 * inside mosquitto_publish, which we call with the lock held) */
	pthread_mutex_t lock;
	struct entry *entries;
	size_t cap, used;
	int head, tail, free_head;
	int n_inflight;
	bool overflow;
	uint64_t overflow_gen, refill_asked_gen;
	int64_t refill_asked_ns;
	struct status_snapshot snap;
	bool status_dirty;
	uint64_t n_published, n_republished, n_acked, n_dropped, n_reconnects, n_connect_failures;

	/* MQTT thread only */
	struct mosquitto *mosq;
	atomic_bool connected; /* also read by get_stats */
	bool conn_lost, ever_connected;
	int64_t attempt_ns, next_attempt_ns, next_status_ns;
	double backoff_s;
	uint64_t connection; /* counts connections, for the logs */
	int final_status_mid; /* the "offline" status at stop, until its PUBACK */
	uint64_t streak; /* failed attempts since the last connection */
	int64_t failure_logged_ns;
};

static int64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

static int64_t wall_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * WIM_NS_PER_S + ts.tv_nsec;
}

static void wake(struct mqtt_sink *m)
{
	uint64_t one = 1;
	if (write(m->efd, &one, sizeof(one)) < 0) {
		/* the counter saturates only if nobody reads: the thread is awake anyway */
	}
}

/* ---- the list of unacknowledged records (lock held) ---- */

static void list_unlink(struct mqtt_sink *m, int i)
{
	struct entry *e = &m->entries[i];
	if (e->prev >= 0)
		m->entries[e->prev].next = e->next;
	else
		m->head = e->next;
	if (e->next >= 0)
		m->entries[e->next].prev = e->prev;
	else
		m->tail = e->prev;
	if (e->state == E_INFLIGHT)
		m->n_inflight--;
	free(e->payload);
	memset(e, 0, sizeof(*e));
	e->state = E_FREE;
	e->prev = -1;
	e->next = m->free_head;
	m->free_head = i;
	m->used--;
}

static int list_append(struct mqtt_sink *m, const char *record_id, int lane, char *payload, size_t len)
{
	int i = m->free_head;
	if (i < 0)
		return -ENOSPC;
	struct entry *e = &m->entries[i];
	m->free_head = e->next;
	*e = (struct entry){
		.prev = m->tail, .next = -1, .state = E_QUEUED, .lane = lane, .payload = payload, .len = len
	};
	COPY_STR(e->record_id, record_id);
	if (m->tail >= 0)
		m->entries[m->tail].next = i;
	else
		m->head = i;
	m->tail = i;
	m->used++;
	return 0;
}

static int list_find_id(struct mqtt_sink *m, const char *record_id)
{
	for (int i = m->head; i >= 0; i = m->entries[i].next)
		if (!strcmp(m->entries[i].record_id, record_id))
			return i;
	return -1;
}

/* Memory is full: push out the oldest record that is not on the wire (it stays in the outbox);
 * only if everything is in flight, the oldest of all (its PUBACK is then simply ignored). */
static void list_drop_oldest(struct mqtt_sink *m)
{
	int victim = m->head;
	for (int i = m->head; i >= 0; i = m->entries[i].next)
		if (m->entries[i].state == E_QUEUED) {
			victim = i;
			break;
		}
	if (victim < 0)
		return;
	list_unlink(m, victim);
	m->n_dropped++;
	m->overflow = true;
	m->overflow_gen++;
}

/* ---- status payloads ---- */

/* "online" with counters; "offline" when we stop; the will ("offline", without a time: it is
 * set at each connection and published by the broker whenever the connection dies). */
enum status_kind { STATUS_ONLINE, STATUS_STOPPED, STATUS_WILL };

static char *status_json(struct mqtt_sink *m, enum status_kind kind)
{
	char tbuf[40];
	json_t *o = json_pack("{s:i,s:s,s:s}", "schema_version", WIM_RECORD_SCHEMA_VERSION, "state",
			      kind == STATUS_ONLINE ? "online" : "offline", "station", m->station);
	if (!o)
		return NULL;
	if (kind != STATUS_WILL) {
		int64_t now = wall_ns();
		json_object_set_new(o, "t_ns", json_integer((json_int_t)now));
		json_object_set_new(o, "time", json_string(wim_time_format_utc(now, tbuf, sizeof(tbuf))));
	}
	if (kind == STATUS_STOPPED)
		json_object_set_new(o, "reason", json_string("stopped"));
	if (kind == STATUS_ONLINE) {
		pthread_mutex_lock(&m->lock);
		if (m->snap.have) {
			json_object_set_new(o, "daemon_state", json_string(m->snap.state));
			json_object_set_new(o, "alarm", json_string(m->snap.alarm));
			json_object_set_new(o, "vehicles", json_integer((json_int_t)m->snap.vehicles));
			json_object_set_new(o, "records_archived",
					    json_integer((json_int_t)m->snap.records_archived));
			json_object_set_new(o, "records_dropped",
					    json_integer((json_int_t)m->snap.records_dropped));
			json_object_set_new(o, "archive_backlog",
					    json_integer((json_int_t)m->snap.archive_backlog));
		}
		json_object_set_new(o, "mqtt",
				    json_pack("{s:I,s:I,s:I,s:I,s:I,s:I}", "published",
					      (json_int_t)m->n_published, "republished",
					      (json_int_t)m->n_republished, "acknowledged",
					      (json_int_t)m->n_acked, "pending", (json_int_t)m->used,
					      "dropped_from_memory", (json_int_t)m->n_dropped, "reconnects",
					      (json_int_t)m->n_reconnects));
		pthread_mutex_unlock(&m->lock);
	}
	char *s = json_dumps(o, JSON_COMPACT | JSON_PRESERVE_ORDER);
	json_decref(o);
	return s;
}

/* Returns the message id (0 with QoS 0, -1 on failure). */
static int publish_status(struct mqtt_sink *m, enum status_kind kind)
{
	char *s = status_json(m, kind);
	if (!s)
		return -1;
	int qos = m->cfg.qos > 0 ? 1 : 0, mid = -1;
	int rc = mosquitto_publish(m->mosq, &mid, m->status_topic, (int)strlen(s), s, qos, true);
	if (rc != MOSQ_ERR_SUCCESS) {
		log_debug("mqtt", "status: %s", mosquitto_strerror(rc));
		mid = -1;
	}
	free(s);
	m->next_status_ns = mono_ns() + (int64_t)(m->status_interval_s * 1e9);
	return qos ? mid : 0;
}

/* A broker that is down produces one failure per attempt: say it at the first failure of a
 * streak and then every few minutes, the rest goes to debug. */
#define FAILURE_REMIND_NS (600 * WIM_NS_PER_S)

static void __attribute__((format(printf, 2, 3))) note_failure(struct mqtt_sink *m, const char *fmt, ...)
{
	char msg[256];
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(msg, sizeof(msg), fmt, ap);
	va_end(ap);
	int64_t now = mono_ns();
	m->streak++;
	if (m->streak == 1 || now - m->failure_logged_ns > FAILURE_REMIND_NS) {
		log_warning("mqtt", "%s:%d: %s (attempt %llu, retrying with back-off up to %.0f s)",
			    m->cfg.host, m->cfg.port, msg, (unsigned long long)m->streak,
			    m->cfg.reconnect_max_s);
		m->failure_logged_ns = now;
	} else {
		log_debug("mqtt", "%s:%d: %s (attempt %llu)", m->cfg.host, m->cfg.port, msg,
			  (unsigned long long)m->streak);
	}
}

/* ---- libmosquitto callbacks (MQTT thread, inside mosquitto_loop_*) ---- */

static void on_connect(struct mosquitto *mosq, void *obj, int rc)
{
	struct mqtt_sink *m = obj;
	if (rc != 0) {
		note_failure(m, "broker refused the connection: %s", mosquitto_connack_string(rc));
		m->conn_lost = true;
		return;
	}
	m->connected = true;
	m->streak = 0;
	m->backoff_s = m->cfg.reconnect_min_s;
	pthread_mutex_lock(&m->lock);
	if (m->ever_connected)
		m->n_reconnects++;
	size_t pending = m->used;
	pthread_mutex_unlock(&m->lock);
	log_notice("mqtt", "connected to %s:%d%s, %zu record(s) to publish", m->cfg.host, m->cfg.port,
		   m->ever_connected ? " again" : "", pending);
	m->ever_connected = true;
	publish_status(m, STATUS_ONLINE);
}

static void on_disconnect(struct mosquitto *mosq, void *obj, int rc)
{
	struct mqtt_sink *m = obj;
	if (m->connected && !atomic_load(&m->stop))
		log_warning("mqtt", "connection to %s:%d lost: %s", m->cfg.host, m->cfg.port,
			    rc ? mosquitto_strerror(rc) : "disconnected");
	m->conn_lost = true;
}

static void on_publish(struct mosquitto *mosq, void *obj, int mid)
{
	struct mqtt_sink *m = obj;
	char id[WIM_RECORD_ID_LEN];
	bool found = false;
	if (mid == m->final_status_mid)
		m->final_status_mid = 0;
	pthread_mutex_lock(&m->lock);
	for (int i = m->head; i >= 0; i = m->entries[i].next) {
		struct entry *e = &m->entries[i];
		if (e->state == E_INFLIGHT && e->mid == mid) {
			COPY_STR(id, e->record_id);
			list_unlink(m, i);
			m->n_acked++;
			found = true;
			break;
		}
	}
	pthread_mutex_unlock(&m->lock);
	/* a mid we do not know is the status message, or a record pushed out while in flight */
	if (found && m->hooks.acked)
		m->hooks.acked(m->hooks.ctx, id);
}

static void on_log(struct mosquitto *mosq, void *obj, int level, const char *str)
{
	if (level & (MOSQ_LOG_ERR | MOSQ_LOG_WARNING))
		log_debug("mqtt", "libmosquitto: %s", str);
}

/* ---- connection management (MQTT thread) ---- */

static void schedule_retry(struct mqtt_sink *m)
{
	int64_t now = mono_ns();
	m->next_attempt_ns = now + (int64_t)(m->backoff_s * 1e9);
	m->backoff_s *= 2;
	if (m->backoff_s > m->cfg.reconnect_max_s)
		m->backoff_s = m->cfg.reconnect_max_s;
}

/* Everything that was on the wire goes back to the queue: the new connection starts clean. */
static void connection_down(struct mqtt_sink *m)
{
	bool was_connected = m->connected;
	if (m->mosq) {
		mosquitto_destroy(m->mosq);
		m->mosq = NULL;
	}
	m->connected = false;
	m->conn_lost = false;
	pthread_mutex_lock(&m->lock);
	int requeued = 0;
	for (int i = m->head; i >= 0; i = m->entries[i].next) {
		struct entry *e = &m->entries[i];
		if (e->state == E_INFLIGHT) {
			e->state = E_QUEUED;
			e->mid = 0;
			requeued++;
		}
	}
	m->n_inflight = 0;
	if (!was_connected)
		m->n_connect_failures++;
	pthread_mutex_unlock(&m->lock);
	if (requeued)
		log_info("mqtt", "%d unacknowledged record(s) will be published again", requeued);
	schedule_retry(m);
}

static int connection_begin(struct mqtt_sink *m)
{
	m->connection++;
	m->mosq = mosquitto_new(m->client_id, true, m);
	if (!m->mosq) {
		log_error("mqtt", "mosquitto_new failed");
		return -ENOMEM;
	}
	mosquitto_int_option(m->mosq, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
	mosquitto_int_option(m->mosq, MOSQ_OPT_TCP_NODELAY, 1);
	mosquitto_max_inflight_messages_set(m->mosq, (unsigned)m->cfg.max_inflight);
	mosquitto_connect_callback_set(m->mosq, on_connect);
	mosquitto_disconnect_callback_set(m->mosq, on_disconnect);
	mosquitto_publish_callback_set(m->mosq, on_publish);
	mosquitto_log_callback_set(m->mosq, on_log);
	int rc = mosquitto_will_set(m->mosq, m->status_topic, (int)strlen(m->will_payload), m->will_payload,
				    m->cfg.qos > 0 ? 1 : 0, true);
	if (rc == MOSQ_ERR_SUCCESS && m->cfg.username[0])
		rc = mosquitto_username_pw_set(m->mosq, m->cfg.username,
					       m->cfg.password[0] ? m->cfg.password : NULL);
	/* TLS verifies the broker's certificate and host name; without a CA file, against the
	 * system's certificate store */
	if (rc == MOSQ_ERR_SUCCESS && m->cfg.tls)
		rc = mosquitto_tls_set(m->mosq, m->cfg.ca_file[0] ? m->cfg.ca_file : NULL,
				       m->cfg.ca_file[0] ? NULL : WIMD_MQTT_SYSTEM_CA_PATH,
				       m->cfg.cert_file[0] ? m->cfg.cert_file : NULL,
				       m->cfg.key_file[0] ? m->cfg.key_file : NULL, NULL);
	if (rc != MOSQ_ERR_SUCCESS) {
		log_error("mqtt", "client setup: %s", mosquitto_strerror(rc));
		return -EINVAL;
	}
	m->attempt_ns = mono_ns();
	rc = mosquitto_connect_async(m->mosq, m->cfg.host, m->cfg.port, m->cfg.keepalive_s);
	if (rc != MOSQ_ERR_SUCCESS) {
		note_failure(m, "connect: %s",
			     rc == MOSQ_ERR_ERRNO ? strerror(errno) : mosquitto_strerror(rc));
		return -ECONNREFUSED;
	}
	return 0;
}

/* Hand queued records to the connection, oldest first, up to max_inflight on the wire. The
 * in-flight ones are the oldest, so the scan for the next queued record stays short. */
static void send_queued(struct mqtt_sink *m)
{
	char topic[192], id[WIM_RECORD_ID_LEN];
	for (;;) {
		pthread_mutex_lock(&m->lock);
		int i = m->head;
		while (i >= 0 && m->entries[i].state != E_QUEUED)
			i = m->entries[i].next;
		if (i < 0 || m->n_inflight >= m->cfg.max_inflight) {
			pthread_mutex_unlock(&m->lock);
			return;
		}
		struct entry *e = &m->entries[i];
		snprintf(topic, sizeof(topic), "%s/%s/%d/vehicle", m->topic_prefix, m->station, e->lane);
		int mid = 0;
		int rc = mosquitto_publish(m->mosq, &mid, topic, (int)e->len, e->payload, m->cfg.qos, false);
		if (rc != MOSQ_ERR_SUCCESS) {
			pthread_mutex_unlock(&m->lock);
			log_warning("mqtt", "publish: %s", mosquitto_strerror(rc));
			if (rc == MOSQ_ERR_NO_CONN || rc == MOSQ_ERR_CONN_LOST)
				m->conn_lost = true;
			return;
		}
		m->n_published++;
		if (e->sent_before)
			m->n_republished++;
		e->sent_before = true;
		if (m->cfg.qos > 0) {
			e->state = E_INFLIGHT;
			e->mid = mid;
			m->n_inflight++;
			pthread_mutex_unlock(&m->lock);
			continue;
		}
		/* QoS 0: no acknowledgement will come, handed to the socket is as good as it gets */
		COPY_STR(id, e->record_id);
		list_unlink(m, i);
		m->n_acked++;
		pthread_mutex_unlock(&m->lock);
		if (m->hooks.acked)
			m->hooks.acked(m->hooks.ctx, id);
	}
}

static void maybe_ask_refill(struct mqtt_sink *m)
{
	if (!m->hooks.need_refill)
		return;
	pthread_mutex_lock(&m->lock);
	size_t room = m->cap - m->used;
	int64_t now = mono_ns();
	bool ask = m->overflow && room >= (m->cap / 4 > 0 ? m->cap / 4 : 1) &&
		   (m->refill_asked_gen != m->overflow_gen || now - m->refill_asked_ns > REFILL_REPEAT_NS);
	uint64_t gen = m->overflow_gen;
	if (ask) {
		m->refill_asked_gen = gen;
		m->refill_asked_ns = now;
	}
	pthread_mutex_unlock(&m->lock);
	if (ask)
		m->hooks.need_refill(m->hooks.ctx, room, gen);
}

static int poll_timeout_ms(struct mqtt_sink *m, int64_t now, int64_t until)
{
	int64_t t = until - now;
	if (t <= 0)
		return 0;
	t = (t + 999999) / 1000000;
	return t > 1000 ? 1000 : (int)t; /* keepalive and stop checks at least every second */
}

static void drain_eventfd(struct mqtt_sink *m)
{
	uint64_t v;
	if (read(m->efd, &v, sizeof(v)) < 0) {
		/* EAGAIN: nothing pending */
	}
}

static size_t unacked(struct mqtt_sink *m)
{
	pthread_mutex_lock(&m->lock);
	size_t n = m->used;
	pthread_mutex_unlock(&m->lock);
	return n;
}

/* Run one poll round on the connection; false once it is down. */
static bool connection_step(struct mqtt_sink *m, int timeout_ms)
{
	int fd = mosquitto_socket(m->mosq);
	struct pollfd p[2] = { { .fd = m->efd, .events = POLLIN }, { .fd = fd, .events = POLLIN } };
	if (mosquitto_want_write(m->mosq))
		p[1].events |= POLLOUT;
	int n = poll(p, fd >= 0 ? 2 : 1, timeout_ms);
	if (n < 0 && errno != EINTR)
		log_error("mqtt", "poll: %s", strerror(errno));
	if (p[0].revents & POLLIN)
		drain_eventfd(m);
	int rc = MOSQ_ERR_SUCCESS;
	if (fd >= 0 && (p[1].revents & (POLLIN | POLLERR | POLLHUP)))
		rc = mosquitto_loop_read(m->mosq, 1);
	if (rc == MOSQ_ERR_SUCCESS && mosquitto_socket(m->mosq) >= 0 &&
	    ((p[1].revents & POLLOUT) || mosquitto_want_write(m->mosq)))
		rc = mosquitto_loop_write(m->mosq, 1);
	if (rc == MOSQ_ERR_SUCCESS)
		rc = mosquitto_loop_misc(m->mosq);
	if (rc != MOSQ_ERR_SUCCESS && !m->conn_lost) {
		const char *why = rc == MOSQ_ERR_ERRNO ? strerror(errno) : mosquitto_strerror(rc);
		if (m->connected)
			log_warning("mqtt", "connection to %s:%d lost: %s", m->cfg.host, m->cfg.port, why);
		else
			note_failure(m, "connect: %s", why);
		m->conn_lost = true;
	}
	if (!m->connected && !m->conn_lost &&
	    mono_ns() - m->attempt_ns > (int64_t)(WIMD_MQTT_CONNACK_TIMEOUT_S * 1e9)) {
		note_failure(m, "no CONNACK within %.0f s", WIMD_MQTT_CONNACK_TIMEOUT_S);
		m->conn_lost = true;
	}
	return !m->conn_lost;
}

/* Stopping: wait a little for acknowledgements, then say offline ourselves (a clean DISCONNECT
 * does not trigger the will) and close. What stays unacknowledged is in the outbox. */
static void shutdown_connection(struct mqtt_sink *m)
{
	if (!m->mosq)
		return;
	if (m->connected) {
		int64_t deadline = mono_ns() + (int64_t)(WIMD_MQTT_FLUSH_S * 1e9);
		while (m->connected && unacked(m) > 0 && mono_ns() < deadline) {
			send_queued(m);
			if (!connection_step(m, 50))
				break;
		}
		if (!m->conn_lost) {
			/* libmosquitto closes the socket as soon as DISCONNECT is written: with the
			 * status's PUBACK still unread that close is a reset, the broker may lose the
			 * DISCONNECT and publish the will over our status. So wait for the PUBACK. */
			m->final_status_mid = publish_status(m, STATUS_STOPPED);
			for (int i = 0; i < 20 && m->final_status_mid > 0 && !m->conn_lost; i++)
				(void)connection_step(m, 50);
			if (!m->conn_lost) {
				mosquitto_disconnect(m->mosq);
				for (int i = 0; i < 20 && mosquitto_want_write(m->mosq) && !m->conn_lost; i++)
					(void)connection_step(m, 50);
			}
		}
	}
	mosquitto_destroy(m->mosq);
	m->mosq = NULL;
	m->connected = false;
}

static void *mqtt_thread(void *arg)
{
	struct mqtt_sink *m = arg;
	m->next_attempt_ns = mono_ns();
	while (!atomic_load(&m->stop)) {
		int64_t now = mono_ns();
		if (!m->mosq) {
			if (now < m->next_attempt_ns) {
				struct pollfd p = { .fd = m->efd, .events = POLLIN };
				if (poll(&p, 1, poll_timeout_ms(m, now, m->next_attempt_ns)) > 0)
					drain_eventfd(m);
				continue;
			}
			if (connection_begin(m) < 0) {
				connection_down(m);
				continue;
			}
		}
		if (m->connected) {
			send_queued(m);
			pthread_mutex_lock(&m->lock);
			bool dirty = m->status_dirty;
			m->status_dirty = false;
			pthread_mutex_unlock(&m->lock);
			if (dirty || now >= m->next_status_ns)
				publish_status(m, STATUS_ONLINE);
			maybe_ask_refill(m);
		}
		int timeout = m->connected ? poll_timeout_ms(m, now, m->next_status_ns) : 100;
		if (!connection_step(m, timeout))
			connection_down(m);
	}
	shutdown_connection(m);
	size_t left = unacked(m);
	if (left)
		log_notice("mqtt", "stopping with %zu unacknowledged record(s) (kept in the outbox)", left);
	return NULL;
}

/* ---- the sink ops (callers' threads) ---- */

static int enqueue(struct mqtt_sink *m, const char *record_id, int lane, const char *json, bool drop_oldest)
{
	char *payload = strdup(json);
	if (!payload)
		return -ENOMEM;
	pthread_mutex_lock(&m->lock);
	int ret = 0;
	if (list_find_id(m, record_id) >= 0) {
		ret = -EEXIST;
		goto unlock;
	}
	if (m->used == m->cap) {
		if (!drop_oldest) {
			m->overflow = true;
			m->overflow_gen++;
			ret = -ENOSPC;
			goto unlock;
		}
		list_drop_oldest(m);
	}
	ret = list_append(m, record_id, lane, payload, strlen(payload));
	if (ret == 0)
		payload = NULL;
unlock:
	pthread_mutex_unlock(&m->lock);
	free(payload);
	if (ret == 0)
		wake(m);
	return ret;
}

static int mqtt_vehicle(struct wimd_sink *s, const struct wim_vehicle_record *r, const char *json,
			const struct wim_snippet *snippets, int n_snippets)
{
	struct mqtt_sink *m = s->priv;
	char *own = NULL;
	if (!json) {
		own = wim_record_to_json(r);
		if (!own)
			return -ENOMEM;
		json = own;
	}
	int ret = enqueue(m, r->record_id, r->lane, json, true);
	free(own);
	/* the same record twice is already on its way: not an error for the caller */
	return ret == -EEXIST ? 0 : ret;
}

static int mqtt_axle(struct wimd_sink *s, const struct wim_axle_event *e)
{
	return 0; /* axle events go to DDS only */
}

static int mqtt_health(struct wimd_sink *s, const struct wimd_health *h)
{
	struct mqtt_sink *m = s->priv;
	pthread_mutex_lock(&m->lock);
	m->snap.have = true;
	COPY_STR(m->snap.state, h->state);
	COPY_STR(m->snap.alarm, h->alarm);
	m->snap.vehicles = h->pipeline.vehicles;
	m->snap.records_archived = h->records_archived;
	m->snap.records_dropped = h->records_dropped;
	m->snap.archive_backlog = h->archive_backlog;
	m->status_dirty = true;
	pthread_mutex_unlock(&m->lock);
	wake(m);
	return 0;
}

static int mqtt_start(struct wimd_sink *s)
{
	struct mqtt_sink *m = s->priv;
	if (m->thread_started)
		return 0;
	atomic_store(&m->stop, false);
	int r = pthread_create(&m->thread, NULL, mqtt_thread, m);
	if (r) {
		log_error("mqtt", "thread: %s", strerror(r));
		return -r;
	}
	pthread_setname_np(m->thread, "mqtt");
	m->thread_started = true;
	log_info("mqtt", "publishing to %s:%d as %s, topics %s/%s/<lane>/vehicle", m->cfg.host, m->cfg.port,
		 m->client_id, m->topic_prefix, m->station);
	return 0;
}

static void mqtt_stop(struct wimd_sink *s)
{
	struct mqtt_sink *m = s->priv;
	if (!m->thread_started)
		return;
	atomic_store(&m->stop, true);
	wake(m);
	pthread_join(m->thread, NULL);
	m->thread_started = false;
}

static void mqtt_destroy(struct wimd_sink *s)
{
	if (!s)
		return;
	struct mqtt_sink *m = s->priv;
	mqtt_stop(s);
	for (int i = m->head; i >= 0;) {
		int next = m->entries[i].next;
		free(m->entries[i].payload);
		i = next;
	}
	free(m->entries);
	free(m->will_payload);
	pthread_mutex_destroy(&m->lock);
	if (m->efd >= 0)
		close(m->efd);
	free(m);
	mosquitto_lib_cleanup();
}

static const struct wimd_sink_ops mqtt_ops = {
	.name = "mqtt",
	.start = mqtt_start,
	.vehicle = mqtt_vehicle,
	.axle = mqtt_axle,
	.health = mqtt_health,
	.stop = mqtt_stop,
	.destroy = mqtt_destroy,
};

int wimd_sink_mqtt_requeue(struct wimd_sink *s, const char *record_id, int lane, const char *json)
{
	return enqueue(s->priv, record_id, lane, json, false);
}

void wimd_sink_mqtt_refill_done(struct wimd_sink *s, uint64_t generation)
{
	struct mqtt_sink *m = s->priv;
	pthread_mutex_lock(&m->lock);
	if (m->overflow_gen == generation)
		m->overflow = false;
	pthread_mutex_unlock(&m->lock);
}

void wimd_sink_mqtt_get_stats(struct wimd_sink *s, struct wimd_mqtt_stats *ret)
{
	struct mqtt_sink *m = s->priv;
	pthread_mutex_lock(&m->lock);
	*ret = (struct wimd_mqtt_stats){
		.published = m->n_published,
		.republished = m->n_republished,
		.acknowledged = m->n_acked,
		.pending = m->used,
		.dropped_from_memory = m->n_dropped,
		.reconnects = m->n_reconnects,
		.connect_failures = m->n_connect_failures,
		.overflow = m->overflow,
	};
	pthread_mutex_unlock(&m->lock);
	ret->connected = atomic_load(&m->connected);
}

/* A topic level may not be empty nor contain the separators or wildcards. */
static bool topic_level_ok(const char *s)
{
	return s[0] && !strpbrk(s, "/+#");
}

int wimd_sink_mqtt_create(const struct wim_config *cfg, size_t max_pending,
			  const struct wimd_mqtt_hooks *hooks, struct wimd_sink **ret)
{
	const struct wim_mqtt_cfg *c = &cfg->mqtt;
	if (!topic_level_ok(cfg->station.id) || !c->host[0] || c->port <= 0 || c->port > 65535 ||
	    c->qos < 0 || c->qos > 2 || (c->topic_prefix[0] && strpbrk(c->topic_prefix, "+#")))
		return -EINVAL;
	struct mqtt_sink *m = calloc(1, sizeof(*m));
	if (!m)
		return -ENOMEM;
	int ret_err = -ENOMEM;
	m->cfg = *c;
	if (m->cfg.keepalive_s <= 0)
		m->cfg.keepalive_s = 30;
	if (m->cfg.keepalive_s < 5)
		m->cfg.keepalive_s = 5;
	if (m->cfg.max_inflight <= 0)
		m->cfg.max_inflight = 20;
	if (!(m->cfg.reconnect_min_s > 0))
		m->cfg.reconnect_min_s = 1;
	if (!(m->cfg.reconnect_max_s >= m->cfg.reconnect_min_s))
		m->cfg.reconnect_max_s = m->cfg.reconnect_min_s > 60 ? m->cfg.reconnect_min_s : 60;
	m->backoff_s = m->cfg.reconnect_min_s;
	m->status_interval_s = cfg->daemon.status_interval_s > 0 ? cfg->daemon.status_interval_s : 10;
	COPY_STR(m->station, cfg->station.id);
	COPY_STR(m->topic_prefix, c->topic_prefix[0] ? c->topic_prefix : "wim");
	size_t pl = strlen(m->topic_prefix);
	while (pl > 0 && m->topic_prefix[pl - 1] == '/')
		m->topic_prefix[--pl] = 0; /* "wim/" and "wim" mean the same */
	if (c->client_id[0])
		COPY_STR(m->client_id, c->client_id);
	else
		snprintf(m->client_id, sizeof(m->client_id), "wimd-%s", m->station);
	snprintf(m->status_topic, sizeof(m->status_topic), "%s/%s/status", m->topic_prefix, m->station);
	if (hooks)
		m->hooks = *hooks;

	m->cap = max_pending ? max_pending : WIMD_MQTT_DEFAULT_MAX_PENDING;
	m->entries = calloc(m->cap, sizeof(*m->entries));
	if (!m->entries)
		goto free_sink;
	m->head = m->tail = -1;
	for (size_t i = 0; i < m->cap; i++) {
		m->entries[i].prev = -1;
		m->entries[i].next = i + 1 < m->cap ? (int)i + 1 : -1;
	}
	m->free_head = 0;
	m->will_payload = status_json(m, STATUS_WILL);
	if (!m->will_payload)
		goto free_entries;
	m->efd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
	if (m->efd < 0) {
		ret_err = -errno;
		goto free_will;
	}
	pthread_mutexattr_t ma;
	pthread_mutexattr_init(&ma);
	pthread_mutexattr_settype(&ma, PTHREAD_MUTEX_RECURSIVE);
	pthread_mutex_init(&m->lock, &ma);
	pthread_mutexattr_destroy(&ma);
	mosquitto_lib_init();
	m->base = (struct wimd_sink){ .ops = &mqtt_ops, .cfg = cfg, .priv = m };
	*ret = &m->base;
	return 0;

free_will:
	free(m->will_payload);
free_entries:
	free(m->entries);
free_sink:
	free(m);
	return ret_err;
}
