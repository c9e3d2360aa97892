/* source_sim.c: the built-in virtual test rig as a source (the demo's live traffic): loads a
 * scenario, plans it and runs the rig one frame period at a time, encoding each lane's frame
 * into the queue like a DAQ would. Paced (rate 1: real time, data times start at the wall
 * clock) or as fast as the processing thread takes frames (rate 0, times of the scenario).
 * At the end of the plan it is finished, or (loop) the next plan follows seamlessly with the
 * next seed, so live traffic never ends. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "source_common.h"
#include "wim/capture.h"
#include "wim/sim/rig.h"
#include "wim/sim/scenario.h"

struct sim_priv {
	struct wim_scenario *scen;
	struct wim_plan plan;
	struct wim_rig *rig;
	struct wim_capture_meta meta;
	double scale[WIM_MAX_STREAMS][WIM_MAX_STREAM_CHANNELS];
	uint32_t seq[WIM_MAX_STREAMS];
	uint64_t round;
	uint64_t base_seed;
	bool meta_sent;
	bool has_thread;
	int64_t pace_t0_ns, pace_wall0_ns; /* data time t plays at wall0 + (t - t0) / rate */
	bool paced_started;
	uint64_t passages;
};

static int stream_index(const struct sim_priv *p, uint32_t stream_id)
{
	for (int i = 0; i < p->meta.n_streams; i++)
		if (p->meta.streams[i].stream_id == stream_id)
			return i;
	return -1;
}

/* A new plan and rig from the scenario, starting at start_t_ns with the round's seed. */
static int make_round(struct sim_priv *p, int64_t start_t_ns, struct wim_diag *diag)
{
	wim_rig_free(p->rig);
	p->rig = NULL;
	wim_plan_free(&p->plan);
	p->scen->start_t_ns = start_t_ns;
	p->scen->seed = p->base_seed + p->round;
	int e = wim_scenario_plan(p->scen, &p->plan);
	if (e)
		return wim_diag_set(diag, e, p->scen->path, 0, 0, "cannot plan the scenario: %s",
				    wim_strerror(e));
	e = wim_rig_create(p->scen, &p->plan, &p->rig, diag);
	if (e)
		return e;
	wim_rig_meta(p->rig, &p->meta);
	for (int i = 0; i < p->meta.n_streams; i++)
		for (int c = 0; c < p->meta.streams[i].n_channels; c++)
			p->scale[i][c] = p->meta.streams[i].ch[c].scale;
	return 0;
}

static int on_frame(void *ctx, const struct wim_frame_header *hin, const float *samples)
{
	struct wimd_source *s = ctx;
	struct sim_priv *p = s->priv;
	int si = stream_index(p, hin->stream_id);
	if (si < 0)
		return -EINVAL;
	struct wim_frame_header h = *hin;
	h.seq = p->seq[si]++;
	/* a live simulated DAQ drops when the consumer lags; at full speed it waits */
	uint8_t *slot = wimd_source_reserve(s, s->cfg.rate <= 0);
	if (!slot) {
		if (wimd_source_stopping(s))
			return -ECANCELED;
		wimd_source_dropped(s);
		return 0;
	}
	size_t len;
	int e = wim_frame_encode_values(&h, samples, p->scale[si], slot, s->queue.slot_size, &len);
	if (e)
		return e;
	wimd_source_commit(s, len);
	return 0;
}

static int on_truth(void *ctx, const struct wim_truth_vehicle *t)
{
	struct wimd_source *s = ctx;
	struct sim_priv *p = s->priv;
	p->passages++;
	return 0;
}

static int send_meta(struct wimd_source *s, struct sim_priv *p)
{
	uint8_t *buf;
	size_t len;
	int e = wim_meta_frame_encode(&p->meta, &buf, &len);
	if (e)
		return e;
	e = wimd_source_deliver(s, buf, len, true);
	free(buf);
	return e;
}

static void *sim_thread(void *arg)
{
	struct wimd_source *s = arg;
	struct sim_priv *p = s->priv;
	const struct wim_rig_sink sink = { .ctx = s, .frame = on_frame, .truth = on_truth };
	int64_t period_ns = (int64_t)p->scen->frame_samples * WIM_NS_PER_S / p->scen->sample_rate_hz;
	if (!p->meta_sent) {
		if (send_meta(s, p))
			return NULL;
		p->meta_sent = true;
	}
	atomic_store(&s->stats.state, WIMD_SRC_RUNNING);
	p->paced_started = false; /* after a restart, pace from now on */
	while (!wimd_source_stopping(s)) {
		wimd_source_beat(s);
		if (wim_rig_done(p->rig)) {
			if (!s->cfg.loop) {
				log_notice("acq", "source %s: end of the scenario (%llu passages)",
					   s->cfg.name, (unsigned long long)p->passages);
				atomic_store(&s->stats.state, WIMD_SRC_DONE);
				atomic_store(&s->stats.finished, 1);
				return NULL;
			}
			int64_t next_t = wim_rig_now_ns(p->rig);
			p->round++;
			struct wim_diag diag = { 0 };
			if (make_round(p, next_t, &diag)) {
				log_error("acq", "source %s: %s", s->cfg.name, diag.msg);
				atomic_store(&s->stats.state, WIMD_SRC_DONE);
				atomic_store(&s->stats.finished, 1);
				return NULL;
			}
			log_debug("acq", "source %s: scenario round %llu, seed %llu", s->cfg.name,
				  (unsigned long long)p->round, (unsigned long long)p->scen->seed);
		}
		int64_t t = wim_rig_now_ns(p->rig);
		int e = wim_rig_run(p->rig, t + period_ns, &sink);
		if (e == -ECANCELED)
			break;
		if (e) {
			log_error("acq", "source %s: simulation failed: %s", s->cfg.name, wim_strerror(e));
			atomic_store(&s->stats.state, WIMD_SRC_DONE);
			atomic_store(&s->stats.finished, 1);
			return NULL;
		}
		if (s->cfg.rate > 0) {
			if (!p->paced_started) {
				p->paced_started = true;
				p->pace_t0_ns = t;
				p->pace_wall0_ns = wimd_mono_ns();
			}
			int64_t due = p->pace_wall0_ns +
				      (int64_t)((double)(t + period_ns - p->pace_t0_ns) / s->cfg.rate);
			if (wimd_source_sleep_until(s, due, true))
				break;
		}
	}
	return NULL;
}

static int sim_start(struct wimd_source *s)
{
	struct sim_priv *p = s->priv;
	if (!p->meta_sent)
		log_info("acq", "source %s: scenario %s, %d lanes at %u Hz, seed %llu, %s", s->cfg.name,
			 s->cfg.scenario, p->scen->n_lanes, p->scen->sample_rate_hz,
			 (unsigned long long)p->base_seed,
			 s->cfg.rate > 0 ? "real time" : "as fast as possible");
	int e = wimd_source_thread_start(s, sim_thread);
	p->has_thread = e == 0;
	return e;
}

static void sim_stop(struct wimd_source *s)
{
	struct sim_priv *p = s->priv;
	if (!p->has_thread)
		return;
	wimd_source_thread_stop(s);
	p->has_thread = false;
}

static void sim_destroy(struct wimd_source *s)
{
	struct sim_priv *p = s->priv;
	if (p) {
		wim_rig_free(p->rig);
		wim_plan_free(&p->plan);
		free(p->scen);
	}
	free(p);
	wimd_queue_destroy(&s->queue);
	free(s);
}

static const struct wimd_source_ops sim_ops = {
	.kind = "sim",
	.start = sim_start,
	.stop = sim_stop,
	.destroy = sim_destroy,
};

int wimd_source_sim_init(struct wimd_source *s)
{
	struct sim_priv *p = calloc(1, sizeof(*p));
	if (!p)
		return -ENOMEM;
	int e = -ENOMEM;
	p->scen = calloc(1, sizeof(*p->scen));
	if (!p->scen)
		goto free_priv;
	struct wim_diag diag = { 0 };
	char msg[900];
	e = wim_scenario_load(s->cfg.scenario, p->scen, &diag);
	if (e) {
		log_error("acq", "source %s: %s", s->cfg.name, wim_diag_format(&diag, msg, sizeof(msg)));
		goto free_scen;
	}
	p->base_seed = s->cfg.seed >= 0 ? (uint64_t)s->cfg.seed : p->scen->seed;
	/* live traffic carries wall-clock times; a run at full speed keeps the scenario's, so
	 * that it is reproducible */
	int64_t start = p->scen->start_t_ns;
	if (s->cfg.rate > 0)
		start = wimd_real_ns() / 1000000 * 1000000;
	e = make_round(p, start, &diag);
	if (e) {
		log_error("acq", "source %s: %s", s->cfg.name, wim_diag_format(&diag, msg, sizeof(msg)));
		goto free_round;
	}
	size_t slot = 0;
	for (int i = 0; i < p->meta.n_streams; i++) {
		size_t l =
			wim_frame_len((uint32_t)(p->meta.streams[i].n_channels * p->scen->frame_samples * 4));
		if (l > slot)
			slot = l;
	}
	uint8_t *mbuf;
	size_t mlen;
	e = wim_meta_frame_encode(&p->meta, &mbuf, &mlen);
	if (e)
		goto free_round;
	free(mbuf);
	if (mlen > slot)
		slot = mlen;
	e = wimd_source_queue_init(s, slot);
	if (e)
		goto free_round;
	s->ops = &sim_ops;
	s->priv = p;
	return 0;

free_round:
	wim_rig_free(p->rig);
	wim_plan_free(&p->plan);
free_scen:
	free(p->scen);
free_priv:
	free(p);
	return e < 0 ? e : -EINVAL;
}
