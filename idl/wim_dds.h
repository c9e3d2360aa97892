/* wim_dds.h: conversion between the core's records (wim/record.h) and the DDS samples of
 * idl/wim.idl, shared by the DDS publisher (daemon/sink_dds.c) and wim-listen. A sample that
 * converts back gives the same wim_record_to_json output as the record it came from. */
#ifndef WIM_DDS_H
#define WIM_DDS_H

#include "wim.h"
#include "wim/record.h"

/* A vehicle sample with storage for its sequences, so that filling one never allocates.
 * It points into itself: initialise it in place with wim_dds_vehicle_init and do not copy it. */
struct wim_dds_vehicle {
	wim_VehicleRecord sample;
	wim_Axle axles[wim_MAX_AXLES];
	wim_AxleGroup groups[wim_MAX_GROUPS];
};

void wim_dds_vehicle_init(struct wim_dds_vehicle *v);
/* -E2BIG if the record has more axles or groups than the type carries (never for a valid record). */
int wim_dds_vehicle_from_record(struct wim_dds_vehicle *v, const struct wim_vehicle_record *r);
/* -E2BIG if the sample carries more axles or groups than a record holds. */
int wim_dds_vehicle_to_record(const wim_VehicleRecord *s, struct wim_vehicle_record *ret);

void wim_dds_axle_from_event(wim_AxleEvent *ret, const struct wim_axle_event *e);
void wim_dds_axle_to_event(const wim_AxleEvent *s, struct wim_axle_event *ret);

#endif
