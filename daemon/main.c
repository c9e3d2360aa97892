/* main.c: wimd, the weigh-in-motion daemon: options, start-up in dependency order (configuration,
 * outputs, processing thread, sources), then the main loop: signals from a signalfd (SIGTERM and
 * SIGINT stop cleanly, SIGHUP reloads), supervision of the sources (a stalled one is restarted),
 * and the systemd protocol (READY, STATUS, RELOADING, STOPPING, a watchdog that is only fed
 * while every thread makes progress). Exit status: 0, 1 runtime failure, 64 usage, 78 config. */
#include <errno.h>
#include <getopt.h>
#include <inttypes.h>
#include <limits.h>
#include <malloc.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <systemd/sd-daemon.h>

#include "log.h"
#include "outputs.h"
#include "process.h"
#include "source.h"
#include "source_common.h"
#include "wim/config.h"
#include "wim_build_config.h"

#define EXIT_USAGE 64 /* sysexits.h EX_USAGE */
#define EXIT_CONFIG 78 /* sysexits.h EX_CONFIG: systemd does not restart on it (RestartPreventExitStatus) */
#define TICK_MS 250
#define CONFIG_TEXT_MAX (4 << 20)

static const char usage_text[] =
	"usage: wimd [--config FILE]\n"
	"       wimd --check-config FILE\n"
	"  -c, --config FILE        run with this configuration (default: "
	"$CONFIGURATION_DIRECTORY/wimd.yaml,\n"
	"                           else /etc/wim/wimd.yaml)\n"
	"  -C, --check-config FILE  validate FILE: prints \"ok\" (exit 0) or file:line:column: error (exit "
	"78)\n"
	"  -V, --version            print the version\n"
	"  -h, --help               this help\n"
	"signals: SIGTERM/SIGINT stop after draining, SIGHUP reloads the configuration file\n";

struct daemon {
	char config_path[PATH_MAX];
	struct wim_config *boot_cfg; /* the outputs keep using it */
	struct wim_config *cfg; /* pipeline and sources */
	struct wimd_outputs *out;
	struct wimd_process *proc;
	int n_sources;
	struct wimd_source *sources[WIM_CFG_MAX_SOURCES];
	/* supervision */
	uint64_t frames_seen[WIM_CFG_MAX_SOURCES];
	uint64_t dropped_seen[WIM_CFG_MAX_SOURCES];
	int stall_count[WIM_CFG_MAX_SOURCES];
	/* watchdog */
	uint64_t wd_usec;
	int64_t next_pet_ns, next_status_ns;
	uint64_t hb_proc;
	uint64_t hb_src[WIM_CFG_MAX_SOURCES];
	bool wd_warned;
	const char *state; /* for STATUS=: starting, running, reloading, stopping */
};

static char *read_text(const char *path)
{
	FILE *f = fopen(path, "rb");
	if (!f)
		return NULL;
	char *buf = malloc(CONFIG_TEXT_MAX + 1);
	size_t n = buf ? fread(buf, 1, CONFIG_TEXT_MAX, f) : 0;
	fclose(f);
	if (buf)
		buf[n] = '\0';
	return buf;
}

/* Load and validate; on failure the diagnostic is logged (file:line:column) and NULL returned. */
static struct wim_config *load_config(const char *path, struct wim_diag *diag)
{
	struct wim_config *c = calloc(1, sizeof(*c));
	if (!c) {
		wim_diag_set(diag, -ENOMEM, path, 0, 0, "out of memory");
		return NULL;
	}
	int e = wim_config_load(path, c, diag);
	if (e) {
		if (!diag->msg[0])
			wim_diag_set(diag, e, path, 0, 0, "%s", wim_strerror(e));
		free(c);
		return NULL;
	}
	/* relative paths are already resolved against the file's directory by the loader */
	return c;
}

static int create_sources(const struct wim_config *c, struct wimd_source **ret);
static void destroy_sources(struct wimd_source **s, int n);

/* What start-up checks before it opens anything: the file, the correction stage it describes
 * and the sources (a scenario that does not load, an allowed address that does not parse). */
static int check_config(const char *path)
{
	struct wim_diag diag = { 0 };
	char msg[1024];
	struct wim_config *c = load_config(path, &diag);
	if (!c) {
		fprintf(stderr, "%s\n", wim_diag_format(&diag, msg, sizeof(msg)));
		return EXIT_CONFIG;
	}
	int rc = EXIT_CONFIG;
	struct wim_pipeline *pipe;
	const struct wim_pipeline_sink none = { 0 };
	if (wim_pipeline_create(c, &none, &pipe, &diag)) {
		fprintf(stderr, "%s\n", wim_diag_format(&diag, msg, sizeof(msg)));
		goto free_config;
	}
	wim_pipeline_free(pipe);
	struct wimd_source *sources[WIM_CFG_MAX_SOURCES];
	if (create_sources(c, sources))
		goto free_config; /* logged with the source's name */
	destroy_sources(sources, c->n_sources);
	printf("ok\n");
	rc = 0;
free_config:
	free(c);
	return rc;
}

static int create_sources(const struct wim_config *c, struct wimd_source **ret)
{
	for (int i = 0; i < c->n_sources; i++) {
		int e = wimd_source_create(&c->sources[i], &ret[i]);
		if (e) {
			log_error("acq", "source %s: %s", c->sources[i].name, wim_strerror(e));
			while (i-- > 0)
				ret[i]->ops->destroy(ret[i]);
			return e;
		}
	}
	return 0;
}

static void start_sources(struct daemon *d)
{
	for (int i = 0; i < d->n_sources; i++) {
		struct wimd_source *s = d->sources[i];
		int e = s->ops->start(s);
		if (e)
			log_error("acq", "source %s: cannot start: %s", s->cfg.name, wim_strerror(e));
		d->frames_seen[i] = atomic_load(&s->stats.frames);
		d->dropped_seen[i] = atomic_load(&s->stats.dropped_full);
		d->stall_count[i] = 0;
		d->hb_src[i] = atomic_load(&s->stats.heartbeat);
	}
}

static void stop_sources(struct wimd_source **s, int n)
{
	for (int i = 0; i < n; i++)
		s[i]->ops->stop(s[i]);
}

static void destroy_sources(struct wimd_source **s, int n)
{
	for (int i = 0; i < n; i++)
		s[i]->ops->destroy(s[i]);
}

static void set_state(struct daemon *d, const char *state)
{
	d->state = state;
	if (d->proc)
		wimd_process_set_state(d->proc, state);
}

static void status_line(struct daemon *d, char *buf, size_t len)
{
	struct wimd_health *h = malloc(sizeof(*h));
	if (!h) {
		snprintf(buf, len, "running");
		return;
	}
	/* the alarm from the last health snapshot, the counters fresh */
	wimd_process_health(d->proc, h);
	wimd_outputs_fill(d->out, h);
	const char *state = d->state;
	if (!strcmp(state, "running") && h->alarm[0])
		state = "degraded";
	uint64_t frames = 0, dropped = 0, rejected = 0;
	for (int i = 0; i < d->n_sources; i++) {
		frames += atomic_load(&d->sources[i]->stats.frames);
		dropped += atomic_load(&d->sources[i]->stats.dropped_full);
		rejected += atomic_load(&d->sources[i]->stats.rejected) +
			    atomic_load(&d->sources[i]->stats.denied);
	}
	int n = snprintf(buf, len,
			 "%s: frames %" PRIu64 " (rejected %" PRIu64 ", dropped %" PRIu64
			 "), vehicles %" PRIu64 ", archived %" PRIu64 ", dds %" PRIu64 ", mqtt %" PRIu64 "%s",
			 state, frames, rejected, dropped, wimd_process_vehicles(d->proc),
			 h->records_archived, h->records_published_dds, h->records_published_mqtt,
			 d->boot_cfg->mqtt.enabled && !h->mqtt_connected ? " (broker down)" : "");
	if (n > 0 && (size_t)n < len && h->alarm[0])
		snprintf(buf + n, len - (size_t)n, "; alarm: %s", h->alarm);
	free(h);
}

static void notify_status(struct daemon *d, const char *prefix)
{
	char line[512];
	status_line(d, line, sizeof(line));
	sd_notifyf(0, "%sSTATUS=%s", prefix ? prefix : "", line);
}

/* A live input that delivered nothing for stall_s is restarted (a fresh socket or
 * connection); the processing thread independently flushes once the input is over. */
static void supervise(struct daemon *d, int64_t now)
{
	for (int i = 0; i < d->n_sources; i++) {
		struct wimd_source *s = d->sources[i];
		uint64_t frames = atomic_load(&s->stats.frames);
		if (frames != d->frames_seen[i]) {
			if (d->stall_count[i] > 0)
				log_notice("acq", "source %s: frames again after %d restarts", s->cfg.name,
					   d->stall_count[i]);
			d->frames_seen[i] = frames;
			d->stall_count[i] = 0;
		}
		uint64_t dropped = atomic_load(&s->stats.dropped_full);
		if (dropped != d->dropped_seen[i] && now >= d->next_status_ns) {
			log_warning("acq",
				    "source %s: %" PRIu64
				    " frames dropped: the processing thread is not keeping up",
				    s->cfg.name, dropped - d->dropped_seen[i]);
			d->dropped_seen[i] = dropped;
		}
		if (s->cfg.stall_s <= 0 || atomic_load(&s->stats.finished))
			continue;
		int64_t last = atomic_load(&s->stats.last_frame_mono_ns);
		if (now - last < (int64_t)(s->cfg.stall_s * 1e9))
			continue;
		char detail[96];
		int n = ++d->stall_count[i];
		snprintf(detail, sizeof(detail), "no frame for %.1f s (restart %d)",
			 (double)(now - last) * 1e-9, n);
		/* an input that never comes back is restarted every stall_s: logged once, archived
		 * at restarts 1, 2, 4, 8 ... (a dozen rows a day, not one every stall_s) */
		if (n == 1)
			log_warning("acq", "source %s: stalled (%s): restarting it", s->cfg.name, detail);
		else
			log_debug("acq", "source %s: still stalled: restart %d", s->cfg.name, n);
		if ((n & (n - 1)) == 0)
			wimd_outputs_source_event(d->out, s->cfg.name, "stalled", detail);
		s->ops->stop(s);
		atomic_store(&s->stats.state, WIMD_SRC_STALLED);
		atomic_fetch_add(&s->stats.restarts, 1);
		int e = s->ops->start(s);
		if (e)
			log_error("acq", "source %s: restart failed: %s", s->cfg.name, wim_strerror(e));
		d->hb_src[i] = atomic_load(&s->stats.heartbeat);
	}
}

/* WATCHDOG=1 only if the processing thread and every running source advanced since the last
 * pet: a thread stuck anywhere lets systemd restart us. */
static void pet_watchdog(struct daemon *d, int64_t now)
{
	if (!d->wd_usec || now < d->next_pet_ns)
		return;
	double margin = d->boot_cfg->daemon.watchdog_margin;
	if (!(margin > 0 && margin < 1))
		margin = 0.5;
	d->next_pet_ns = now + (int64_t)((double)d->wd_usec * 1e3 * margin);
	const char *stuck = NULL;
	uint64_t hb = wimd_process_heartbeat(d->proc);
	if (hb == d->hb_proc)
		stuck = "process";
	d->hb_proc = hb;
	for (int i = 0; i < d->n_sources; i++) {
		struct wimd_source *s = d->sources[i];
		uint64_t b = atomic_load(&s->stats.heartbeat);
		if (b == d->hb_src[i] && !atomic_load(&s->stats.finished) && !stuck)
			stuck = s->cfg.name;
		d->hb_src[i] = b;
	}
	/* the archive's writer has no heartbeat of its own: it progresses if it commits, has
	 * nothing to do, or is retrying a failing database (which raises its own alarm) */
	if (!wimd_outputs_progress(d->out) && !stuck)
		stuck = "archive writer";
	if (stuck) {
		if (!d->wd_warned)
			log_error("main", "thread %s made no progress: not feeding the watchdog", stuck);
		d->wd_warned = true;
		return;
	}
	d->wd_warned = false;
	sd_notify(0, "WATCHDOG=1");
}

static bool same_sources(const struct wim_config *a, const struct wim_config *b)
{
	return a->n_sources == b->n_sources &&
	       memcmp(a->sources, b->sources, sizeof(a->sources[0]) * (size_t)a->n_sources) == 0;
}

static void warn_restart_only(const struct wim_config *a, const struct wim_config *b)
{
	if (memcmp(&a->archive, &b->archive, sizeof(a->archive)))
		log_warning("main", "reload: archive settings change only at restart");
	if (memcmp(&a->dds, &b->dds, sizeof(a->dds)))
		log_warning("main", "reload: DDS settings change only at restart");
	if (memcmp(&a->mqtt, &b->mqtt, sizeof(a->mqtt)))
		log_warning("main", "reload: MQTT settings change only at restart");
	if (strcmp(a->station.id, b->station.id))
		log_warning("main", "reload: the publishers keep station id %s until restart", a->station.id);
}

/* which site set-up is in force: an operator reads it from the start and from each reload */
static void log_site(const struct wim_config *c)
{
	if (c->site_file[0])
		log_info("main", "site file %s (the joint's modes and the calibration)", c->site_file);
	else
		log_info("main", "no site file: the joint's modes and the calibration are the defaults");
	if (c->response_file[0] && c->processing.deconv_min_kmh > 0)
		log_info("main", "joint response %s: the speed of axles from %.0f km/h deconvolved",
			 c->response_file, c->processing.deconv_min_kmh);
	else if (c->response_file[0])
		log_info("main", "joint response %s, not used (processing.deconv_min_kmh 0)",
			 c->response_file);
}

static void reload(struct daemon *d)
{
	sd_notifyf(0, "RELOADING=1\nMONOTONIC_USEC=%" PRIu64 "\nSTATUS=reloading %s",
		   (uint64_t)(wimd_mono_ns() / 1000), d->config_path);
	set_state(d, "reloading");
	log_notice("main", "SIGHUP: reloading %s", d->config_path);
	struct wim_diag diag = { 0 };
	char msg[1024];
	struct wim_pipeline *pipe = NULL;
	struct wimd_source *fresh[WIM_CFG_MAX_SOURCES];
	struct wim_config *c = load_config(d->config_path, &diag);
	if (!c) {
		log_error("cfg", "%s", wim_diag_format(&diag, msg, sizeof(msg)));
		log_error("cfg", "reload failed: keeping the running configuration");
		goto done;
	}
	if (wimd_process_new_pipeline(d->proc, c, &pipe, &diag)) {
		log_error("cfg", "%s", wim_diag_format(&diag, msg, sizeof(msg)));
		log_error("cfg", "reload failed: keeping the running configuration");
		free(c);
		goto done;
	}
	bool new_sources = !same_sources(d->cfg, c);
	if (new_sources && create_sources(c, fresh)) {
		log_error("cfg", "reload failed: keeping the running configuration");
		wim_pipeline_free(pipe);
		free(c);
		goto done;
	}
	warn_restart_only(d->boot_cfg, c);
	wimd_log_set_level(c->logging.level);
	const struct wim_config *old;
	if (new_sources) {
		stop_sources(d->sources, d->n_sources);
		old = wimd_process_swap(d->proc, pipe, c, fresh, c->n_sources);
		destroy_sources(d->sources, d->n_sources);
		d->n_sources = c->n_sources;
		memcpy(d->sources, fresh, sizeof(fresh[0]) * (size_t)c->n_sources);
		start_sources(d);
	} else {
		old = wimd_process_swap(d->proc, pipe, c, d->sources, d->n_sources);
	}
	if (old != d->boot_cfg)
		free((void *)old);
	d->cfg = c;
	char *text = read_text(d->config_path);
	wimd_outputs_config_changed(d->out, c, text);
	free(text);
	log_notice("main", "configuration reloaded (%d lanes, %d sources%s)", c->n_lanes, c->n_sources,
		   new_sources ? ", sources restarted" : "");
	log_site(c);
done:
	set_state(d, "running");
	notify_status(d, "READY=1\n");
}

static int run(struct daemon *d, int sfd)
{
	int tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC | TFD_NONBLOCK);
	if (tfd < 0)
		return -errno;
	struct itimerspec its = { .it_interval = { 0, TICK_MS * 1000000L },
				  .it_value = { 0, TICK_MS * 1000000L } };
	timerfd_settime(tfd, 0, &its, NULL);
	double status_s =
		d->boot_cfg->daemon.status_interval_s > 0 ? d->boot_cfg->daemon.status_interval_s : 10;
	struct pollfd pfd[2] = { { .fd = sfd, .events = POLLIN }, { .fd = tfd, .events = POLLIN } };
	int ret = 0;
	for (;;) {
		if (poll(pfd, 2, -1) < 0 && errno != EINTR) {
			ret = -errno;
			break;
		}
		if (pfd[0].revents & POLLIN) {
			struct signalfd_siginfo si;
			if (read(sfd, &si, sizeof(si)) == (ssize_t)sizeof(si)) {
				if (si.ssi_signo == SIGHUP) {
					reload(d);
				} else if (si.ssi_signo == SIGTERM || si.ssi_signo == SIGINT) {
					log_notice("main", "%s: stopping", strsignal((int)si.ssi_signo));
					break;
				}
			}
		}
		if (pfd[1].revents & POLLIN) {
			uint64_t v;
			if (read(tfd, &v, sizeof(v)) < 0)
				continue;
			int64_t now = wimd_mono_ns();
			supervise(d, now);
			wimd_outputs_tick(d->out);
			pet_watchdog(d, now);
			if (now >= d->next_status_ns) {
				status_s = d->cfg->daemon.status_interval_s > 0
						   ? d->cfg->daemon.status_interval_s
						   : 10;
				d->next_status_ns += (int64_t)(status_s * 1e9);
				if (d->next_status_ns < now)
					d->next_status_ns = now + (int64_t)(status_s * 1e9);
				notify_status(d, NULL);
			}
		}
	}
	close(tfd);
	return ret;
}

static void shutdown_daemon(struct daemon *d)
{
	sd_notify(0, "STOPPING=1\nSTATUS=stopping: draining queues");
	set_state(d, "stopping");
	stop_sources(d->sources, d->n_sources);
	for (int i = 0; i < d->n_sources; i++) {
		const struct wimd_source_stats *st = &d->sources[i]->stats;
		log_info("acq",
			 "source %s: %" PRIu64 " frames queued, %" PRIu64 " dropped, %" PRIu64
			 " rejected, %" PRIu64 " denied, %" PRIu64 " restarts",
			 d->sources[i]->cfg.name, atomic_load(&st->frames), atomic_load(&st->dropped_full),
			 atomic_load(&st->rejected), atomic_load(&st->denied), atomic_load(&st->restarts));
	}
	if (d->proc)
		wimd_process_stop(d->proc);
	if (d->out)
		wimd_outputs_close(d->out);
	d->out = NULL;
	wimd_process_free(d->proc);
	d->proc = NULL;
	destroy_sources(d->sources, d->n_sources);
	d->n_sources = 0;
	if (d->cfg != d->boot_cfg)
		free(d->cfg);
	free(d->boot_cfg);
	log_notice("main", "stopped");
}

static int start(struct daemon *d)
{
	struct wim_diag diag = { 0 };
	char msg[1024];
	d->boot_cfg = d->cfg = load_config(d->config_path, &diag);
	if (!d->cfg) {
		log_error("cfg", "%s", wim_diag_format(&diag, msg, sizeof(msg)));
		return EXIT_CONFIG;
	}
	wimd_log_init(d->cfg->logging.target, d->cfg->logging.level);
	log_info("main", "wimd %s: station %s, %d lanes, %d sources, configuration %s", WIM_VERSION,
		 d->cfg->station.id, d->cfg->n_lanes, d->cfg->n_sources, d->config_path);
	log_site(d->cfg);
	char *text = read_text(d->config_path);
	int e = wimd_outputs_open(d->cfg, text, &d->out, msg, sizeof(msg));
	free(text);
	if (e) {
		log_error("main", "outputs: %s", msg);
		return EXIT_FAILURE;
	}
	e = wimd_process_create(d->cfg, d->out, &d->proc, &diag);
	if (e) {
		log_error("cfg", "correction stage: %s", wim_diag_format(&diag, msg, sizeof(msg)));
		return e == -EINVAL ? EXIT_CONFIG : EXIT_FAILURE;
	}
	e = create_sources(d->cfg, d->sources);
	if (e)
		return e == -EINVAL ? EXIT_CONFIG : EXIT_FAILURE;
	d->n_sources = d->cfg->n_sources;
	e = wimd_process_start(d->proc, d->sources, d->n_sources);
	if (e) {
		log_error("main", "processing thread: %s", wim_strerror(e));
		return EXIT_FAILURE;
	}
	start_sources(d);
	if (sd_watchdog_enabled(0, &d->wd_usec) <= 0)
		d->wd_usec = 0;
	d->hb_proc = wimd_process_heartbeat(d->proc);
	/* configuration, archive, DDS writer and sources are up; MQTT may still be connecting */
	set_state(d, "running");
	notify_status(d, "READY=1\n");
	log_notice("main", "ready%s", d->wd_usec ? " (watchdog on)" : "");
	d->next_status_ns =
		wimd_mono_ns() +
		(int64_t)((d->cfg->daemon.status_interval_s > 0 ? d->cfg->daemon.status_interval_s : 10) *
			  1e9);
	return 0;
}

int main(int argc, char **argv)
{
	static const struct option opts[] = {
		{ "config", required_argument, NULL, 'c' },
		{ "check-config", required_argument, NULL, 'C' },
		{ "version", no_argument, NULL, 'V' },
		{ "help", no_argument, NULL, 'h' },
		{ 0 },
	};
	/* Resident memory must stay flat for years: blocks of 256 KiB and more (a slow vehicle's
	 * raw snippet, the archive's compression buffers) are mapped and unmapped on their own
	 * instead of glibc raising its threshold and keeping them in the heap, and the threads
	 * share two arenas instead of one 64 MiB arena each. */
	mallopt(M_MMAP_THRESHOLD, 256 * 1024);
	mallopt(M_ARENA_MAX, 2);
	struct daemon *d = calloc(1, sizeof(*d));
	if (!d)
		return EXIT_FAILURE;
	d->state = "starting";
	const char *config = NULL;
	int o;
	while ((o = getopt_long(argc, argv, "c:C:Vh", opts, NULL)) != -1) {
		switch (o) {
		case 'c':
			config = optarg;
			break;
		case 'C':
			free(d);
			return check_config(optarg);
		case 'V':
			printf("wimd %s\n", WIM_VERSION);
			free(d);
			return 0;
		case 'h':
			fputs(usage_text, stdout);
			free(d);
			return 0;
		default:
			fputs(usage_text, stderr);
			free(d);
			return EXIT_USAGE;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "wimd: unexpected argument '%s'\n%s", argv[optind], usage_text);
		free(d);
		return EXIT_USAGE;
	}
	if (config)
		snprintf(d->config_path, sizeof(d->config_path), "%s", config);
	else if (getenv("CONFIGURATION_DIRECTORY"))
		snprintf(d->config_path, sizeof(d->config_path), "%s/wimd.yaml",
			 getenv("CONFIGURATION_DIRECTORY"));
	else
		snprintf(d->config_path, sizeof(d->config_path), "/etc/wim/wimd.yaml");
	wimd_log_init(WIM_LOG_AUTO, LOG_INFO);

	/* every thread inherits the mask: the signals arrive only through the signalfd */
	sigset_t mask;
	sigemptyset(&mask);
	sigaddset(&mask, SIGTERM);
	sigaddset(&mask, SIGINT);
	sigaddset(&mask, SIGHUP);
	pthread_sigmask(SIG_BLOCK, &mask, NULL);
	signal(SIGPIPE, SIG_IGN);
	int sfd = signalfd(-1, &mask, SFD_CLOEXEC);
	if (sfd < 0) {
		log_error("main", "signalfd: %s", strerror(errno));
		free(d);
		return EXIT_FAILURE;
	}
	int rc = start(d);
	if (rc == 0) {
		int e = run(d, sfd);
		if (e) {
			log_error("main", "main loop: %s", wim_strerror(e));
			rc = EXIT_FAILURE;
		}
	}
	shutdown_daemon(d);
	close(sfd);
	free(d);
	return rc;
}
