// SPDX-License-Identifier: Apache-2.0
#pragma once
// The beauty composition moved to core/compose.h (the planner's zero layers use it too,
// and plan/ does not include estimate/). Kept so the estimators' includes need no edit.

#include "core/compose.h"
