/* rig_channels.h: the channel list of one lane of the virtual test rig's station (a stream per
 * lane: the six bearings, then the gap sensor) as YAML for the configurations of tests that
 * feed the pipeline the rig's frames (test_pipeline, fuzz_pipeline) or need a valid station
 * (test_calibrate). */
#ifndef WIM_TEST_RIG_CHANNELS_H
#define WIM_TEST_RIG_CHANNELS_H

#define LANE_CHANNELS(l)                                                                                     \
	"    channels:\n"                                                                                    \
	"      - {name: L" #l "_B1_F, stream: " #l ", index: 0, bar: 1, end: front}\n"                       \
	"      - {name: L" #l "_B1_R, stream: " #l ", index: 1, bar: 1, end: rear}\n"                        \
	"      - {name: L" #l "_B2_F, stream: " #l ", index: 2, bar: 2, end: front}\n"                       \
	"      - {name: L" #l "_B2_R, stream: " #l ", index: 3, bar: 2, end: rear}\n"                        \
	"      - {name: L" #l "_B3_F, stream: " #l ", index: 4, bar: 3, end: front}\n"                       \
	"      - {name: L" #l "_B3_R, stream: " #l ", index: 5, bar: 3, end: rear}\n"                        \
	"      - {name: L" #l "_GAP, stream: " #l ", index: 6, end: gap}\n"

#endif
