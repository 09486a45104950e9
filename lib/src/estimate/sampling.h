// SPDX-License-Identifier: Apache-2.0
#pragma once
// Deterministic sampling helpers: integer hashes, the Hammersley set, an orthonormal
// basis and the cosine-weighted hemisphere map. Everything is a pure function of its
// arguments, which is what makes results independent of the thread count and stable
// from frame to frame (the pattern depends on pixel coordinates and a seed only).

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>

namespace ssdo {

/// A well-mixing 32-bit integer hash (lowbias32, by Chris Wellons).
inline std::uint32_t hash_u32(std::uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}

inline std::uint32_t hash_combine(std::uint32_t a, std::uint32_t b)
{
    return hash_u32(a ^ (hash_u32(b) + 0x9e3779b9u + (a << 6) + (a >> 2)));
}

/// Maps a hash to [0, 1) with 24 bits (exactly representable in float).
inline float hash_to_unit(std::uint32_t h)
{
    return float(h >> 8) * (1.0f / 16777216.0f);
}

/// Van der Corput radical inverse in base 2, in [0, 1).
inline float radical_inverse2(std::uint32_t i)
{
    i = (i << 16) | (i >> 16);
    i = ((i & 0x55555555u) << 1) | ((i & 0xAAAAAAAAu) >> 1);
    i = ((i & 0x33333333u) << 2) | ((i & 0xCCCCCCCCu) >> 2);
    i = ((i & 0x0F0F0F0Fu) << 4) | ((i & 0xF0F0F0F0u) >> 4);
    i = ((i & 0x00FF00FFu) << 8) | ((i & 0xFF00FF00u) >> 8);
    return float(i >> 8) * (1.0f / 16777216.0f);
}

/// Adds a toroidal shift (Cranley–Patterson rotation) and wraps to [0, 1).
inline float wrap_add(float a, float b)
{
    float s = a + b;
    return s >= 1.0f ? s - 1.0f : s;
}

/// Orthonormal basis (t, b, n) around unit n (Duff et al., "Building an Orthonormal
/// Basis, Revisited", JCGT 2017). The paper switches on the sign of n.z, which makes the
/// frame — and so the sample pattern — jump where n.z crosses 0; in camera space that is
/// every wall seen edge-on, so a tiny change of camera flipped whole walls' patterns.
/// The formula is only singular at n.z = −1 for sign +1, and a normal facing the camera
/// has n.z > −0.5 in any sane field of view, so the switch moves there.
inline void orthonormal_basis(const glm::vec3& n, glm::vec3& t, glm::vec3& b)
{
    float sign = n.z < -0.5f ? -1.0f : 1.0f;
    float a = -1.0f / (sign + n.z);
    float c = n.x * n.y * a;
    t = glm::vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = glm::vec3(c, sign + n.y * n.y * a, -n.y);
}

/// Cosine-weighted hemisphere direction around +z from (u1, u2) ∈ [0,1)²
/// (Malley's method: uniform disk, lifted). pdf = cos θ / π.
inline glm::vec3 cosine_hemisphere(float u1, float u2)
{
    float r = std::sqrt(u1);
    float phi = 6.28318530717958647692f * u2;
    float z = std::sqrt(std::fmax(0.0f, 1.0f - u1));
    return glm::vec3(r * std::cos(phi), r * std::sin(phi), z);
}

}  // namespace ssdo
