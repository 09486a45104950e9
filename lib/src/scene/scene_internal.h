// SPDX-License-Identifier: Apache-2.0
#pragma once
// Helpers shared by the files of lib/src/scene.

#include <ssdo/scene.h>
#include <ssdo/status.h>

namespace ssdo {
namespace detail {

/// Checks a render's buffers against its size and the size of the scene's camera.
Status check_render(const SceneRender& render, const Scene& scene);

}  // namespace detail
}  // namespace ssdo
