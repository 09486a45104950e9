// SPDX-License-Identifier: Apache-2.0
#pragma once
/// @file ssdo.h
/// Umbrella header of libssdo: Screen-Space Directional Occlusion (Ritschel, Grosch,
/// Seidel, I3D 2009) for renderer AOVs. See compute.h for the calling convention.

#include <ssdo/aov_image.h>
#include <ssdo/camera.h>
#include <ssdo/color.h>
#include <ssdo/compute.h>
#include <ssdo/env.h>
#include <ssdo/frame.h>
#include <ssdo/io.h>
#include <ssdo/options.h>
#include <ssdo/peel.h>
#include <ssdo/pipeline.h>
#include <ssdo/plan.h>
#include <ssdo/reference.h>
#include <ssdo/scene.h>
#include <ssdo/settings.h>
#include <ssdo/status.h>
#include <ssdo/version.h>
