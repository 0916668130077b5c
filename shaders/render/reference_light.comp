#version 460
// The reference renderer's light integral on the GPU (docs/accuracy.md "The light integral on the GPU"):
// for each query point x, E(x) = sum over the sources of power * T(x, w), T the transmittance of the
// straight light ray through the fur's medium, integrated exactly over the density's reconstruction as
// engine/src/reference.cpp does it in double precision (its CPU twin): the same fur intervals, the same
// chords, the same cell walk, in float. One workgroup per query; its invocations share the directions and
// add their sums in shared memory.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_control_flow_attributes : require

#include "common/polyglot.h"
#include "common/reference_interface.h"

layout(local_size_x = REFERENCE_GROUP_SIZE) in;

layout(std430, binding = 0) readonly buffer ParamsBuffer { ReferenceLightParams params; };
// The density through a texel view: lavapipe turns a storage-buffer read with a different address per lane
// into a loop over the lanes, a texel fetch into one gather (docs/bake.md "Performance").
layout(binding = 1) uniform samplerBuffer density_texels;
// Source i: sources[2 i] = (direction towards the light, 0), sources[2 i + 1] = (power, 0): pi E for a
// directional light, radiance * 4 pi / N for an environment direction.
layout(std430, binding = 2) readonly buffer SourceBuffer { vec4 sources[]; };
// (position, 1 if on the skin else 0).
layout(std430, binding = 3) readonly buffer QueryBuffer { vec4 queries[]; };
// (E, flags): the flags REFERENCE_* of shaders/common/reference_interface.h, 0 when every ray was integrated.
layout(std430, binding = 4) writeonly buffer ResultBuffer { vec4 results[]; };

layout(push_constant) uniform Push { ReferenceLightPush push; };

const float TWO_PI = 2.0 * PELT_PI;
// FLT_MAX: beyond every ray parameter and chord fraction (stands for the CPU twin's infinity).
const float NEVER = 3.402823466e+38;

// Every loop iteration of the invocation is counted: llvmpipe ends an invocation's loops silently past
// 65535 iterations in total, so the pass stops first and says so.
uint g_iterations = 0u;
uint g_flags = 0u;

bool next_iteration() {
    ++g_iterations;
    if (g_iterations > params.loop_budget) {
        g_flags |= REFERENCE_LOOP_BUDGET_EXCEEDED;
        return false;
    }
    return true;
}

float density_at(int i) {
    return texelFetch(density_texels, i).r;
}

// x mod n in [0, n), for negative x too.
int wrap_index(int x, int n) {
    const int r = x - n * (x / n);
    return r < 0 ? r + n : r;
}

// A parameter difference across a periodic seam, in (-1/2, 1/2].
float seam_difference(float d) {
    return d > 0.5 ? d - 1.0 : (d <= -0.5 ? d + 1.0 : d);
}

// atan2(y, x) to a few float ulps (absolute), with atan2(0, 0) = 0 as C++'s. GLSL's atan may be 4096 ulps
// off (the Vulkan precision rules), and lavapipe's is: an error of 1e-4 radians in v is a fifth of a
// quarter-voxel chord on the sphere, which measured as 0.7% of the light at some skin points. The argument
// is reduced to |a| <= tan(pi / 12) by atan(a) = pi / 6 + atan((a sqrt(3) - 1) / (sqrt(3) + a)), where the
// Taylor series to a^11 leaves at most tan(pi / 12)^13 / 13 = 2.8e-9.
float angle(float y, float x) {
    const float ax = abs(x);
    const float ay = abs(y);
    const float big = max(ax, ay);
    if (big == 0.0) {
        return 0.0;
    }
    float a = min(ax, ay) / big; // in [0, 1]
    const float sqrt3 = 1.7320508075688772;
    const float tan_pi_12 = 0.2679491924311227; // 2 - sqrt(3)
    float offset = 0.0;
    if (a > tan_pi_12) {
        a = (a * sqrt3 - 1.0) / (sqrt3 + a);
        offset = PELT_PI / 6.0;
    }
    const float a2 = a * a;
    float r = a * (1.0 + a2 * (-1.0 / 3.0 + a2 * (1.0 / 5.0 + a2 * (-1.0 / 7.0 + a2 * (1.0 / 9.0 + a2 * (-1.0 / 11.0))))));
    r += offset;
    if (ay > ax) {
        r = 0.5 * PELT_PI - r;
    }
    if (x < 0.0) {
        r = PELT_PI - r;
    }
    return y < 0.0 ? -r : r;
}

struct ShellPoint {
    float u;
    float v;
    float h;
};

ShellPoint shell_point(vec3 p) {
    const float length_l = params.fur.x;
    ShellPoint s;
    if (params.kind == REFERENCE_PLANE) {
        s.u = p.x / params.surface.x + 0.5;
        s.v = p.y / params.surface.x + 0.5;
        s.h = p.z / length_l;
    } else if (params.kind == REFERENCE_SPHERE) {
        const float r = length(p);
        s.h = (r - params.surface.x) / length_l;
        const float u = angle(p.y, p.x) / TWO_PI;
        s.u = u < 0.0 ? u + 1.0 : u;
        // acos(z / r) as the angle of (z, |xy|): no cancellation near the poles, no GLSL acos.
        s.v = r > 0.0 ? 1.0 - angle(length(p.xy), p.z) / PELT_PI : 0.5;
    } else {
        const float radial = length(p.xy);
        const float a = radial - params.surface.x;
        const float u = angle(p.y, p.x) / TWO_PI;
        s.u = u < 0.0 ? u + 1.0 : u;
        const float v = angle(p.z, a) / TWO_PI;
        s.v = v < 0.0 ? v + 1.0 : v;
        s.h = (length(vec2(a, p.z)) - params.surface.y) / length_l;
    }
    return s;
}

vec3 skin_normal(vec3 p) {
    if (params.kind == REFERENCE_PLANE) {
        return vec3(0.0, 0.0, 1.0);
    }
    if (params.kind == REFERENCE_SPHERE) {
        const float r = length(p);
        return r > 0.0 ? p / r : vec3(0.0, 0.0, 1.0);
    }
    const float radial = length(p.xy);
    const vec3 outward = radial > 0.0 ? vec3(p.xy / radial, 0.0) : vec3(1.0, 0.0, 0.0);
    const vec3 n = (radial - params.surface.x) * outward + vec3(0.0, 0.0, p.z);
    const float l = length(n);
    return l > 0.0 ? n / l : outward;
}

// The volume's x and y per unit of u and v.
vec2 volume_per_uv() {
    return params.fur.yz * params.cell.xy * vec2(float(params.size_x), float(params.size_y));
}

vec3 volume_point(ShellPoint s) {
    return vec3(vec2(s.u, s.v) * volume_per_uv(), clamp(s.h, 0.0, 1.0) * params.cell.w);
}

// s1's volume point continued from (s0, q0) the short way round the closed surfaces' seams.
vec3 chord_end(ShellPoint s0, vec3 q0, ShellPoint s1) {
    float du = s1.u - s0.u;
    float dv = s1.v - s0.v;
    if (params.kind != REFERENCE_PLANE) {
        du = seam_difference(du);
    }
    if (params.kind == REFERENCE_TORUS) {
        dv = seam_difference(dv);
    }
    return vec3(q0.xy + vec2(du, dv) * volume_per_uv(), clamp(s1.h, 0.0, 1.0) * params.cell.w);
}

float volume_stretch(vec3 dq) {
    const vec3 s = abs(dq) / params.cell.xyz;
    return max(s.x, max(s.y, s.z));
}

// The density of the current cell of a walk: its four bilinear corners (or the voxel's value in f00).
struct Cell {
    float f00;
    float f10;
    float f01;
    float f11;
    float curvature; // coefficient of s^2 of the bilinear function along the chord
    bool empty;
};

Cell load_cell(ivec3 n, int ix, int iy, vec3 dc, bool bilinear) {
    const int nx = int(params.size_x);
    const int ny = int(params.size_y);
    const int level = clamp(n.z, 0, int(params.size_z) - 1) * nx * ny;
    Cell c;
    if (bilinear) {
        const int ix1 = ix + 1 == nx ? 0 : ix + 1;
        const int row0 = level + iy * nx;
        const int row1 = level + (iy + 1 == ny ? 0 : iy + 1) * nx;
        c.f00 = density_at(row0 + ix);
        c.f10 = density_at(row0 + ix1);
        c.f01 = density_at(row1 + ix);
        c.f11 = density_at(row1 + ix1);
        c.curvature = (c.f00 - c.f10 - c.f01 + c.f11) * dc.x * dc.y;
        c.empty = c.f00 + c.f10 + c.f01 + c.f11 == 0.0;
    } else {
        c.f00 = density_at(level + iy * nx + ix);
        c.f10 = 0.0;
        c.f01 = 0.0;
        c.f11 = 0.0;
        c.curvature = 0.0;
        c.empty = c.f00 == 0.0;
    }
    return c;
}

float cell_value(Cell c, vec3 c0, vec3 dc, ivec3 n, float t) {
    const float fx = c0.x + t * dc.x - float(n.x);
    const float fy = c0.y + t * dc.y - float(n.y);
    const float bottom = c.f00 + (c.f10 - c.f00) * fx;
    const float top = c.f01 + (c.f11 - c.f01) * fx;
    return bottom + (top - bottom) * fy;
}

// integral rho dl along the straight volume segment q0 -> q1 (volume units), exactly: cut where it
// crosses the reconstruction's cell boundaries, each piece constant (nearest) or quadratic (bilinear along
// a line: the trapezoid plus its exact correction). Stops once the depth exceeds `limit`.
float chord_depth(vec3 q0, vec3 q1, float limit) {
    const vec3 dq = q1 - q0;
    const float chord_length = length(dq);
    if (!(chord_length > 0.0)) {
        return 0.0;
    }
    const bool bilinear = params.bilinear != 0u;
    const float offset = bilinear ? 0.5 : 0.0;
    const vec3 c0 = vec3(q0.x / params.cell.x - offset, q0.y / params.cell.y - offset, q0.z / params.cell.z);
    const vec3 dc = dq / params.cell.xyz;
    ivec3 n = ivec3(floor(c0));
    vec3 next_s;
    vec3 advance;
    ivec3 step_n;
    [[unroll]] for (int a = 0; a < 3; ++a) {
        if (dc[a] > 0.0) {
            advance[a] = 1.0 / dc[a];
            next_s[a] = (float(n[a] + 1) - c0[a]) * advance[a];
            step_n[a] = 1;
        } else if (dc[a] < 0.0) {
            advance[a] = -1.0 / dc[a];
            next_s[a] = (c0[a] - float(n[a])) * advance[a];
            step_n[a] = -1;
        } else {
            advance[a] = 0.0;
            next_s[a] = NEVER;
            step_n[a] = 0;
        }
    }
    const int nx = int(params.size_x);
    const int ny = int(params.size_y);
    int ix = wrap_index(n.x, nx);
    int iy = wrap_index(n.y, ny);
    Cell c = load_cell(n, ix, iy, dc, bilinear);
    float f_start = bilinear && !c.empty ? cell_value(c, c0, dc, n, 0.0) : 0.0;
    float s = 0.0;
    float depth = 0.0;
    while (next_iteration()) {
        if (n.z >= params.top_empty_level && step_n.z >= 0) {
            break;
        }
        const float s_end = min(min(next_s.x, next_s.y), min(next_s.z, 1.0));
        float f_end = f_start;
        if (s_end > s && !c.empty) {
            const float ds = s_end - s;
            float piece;
            if (bilinear) {
                f_end = cell_value(c, c0, dc, n, s_end);
                piece = (0.5 * (f_start + f_end) * ds - c.curvature * ds * ds * ds / 6.0) * chord_length;
            } else {
                piece = c.f00 * ds * chord_length;
            }
            depth += piece;
            if (depth > limit) {
                return depth;
            }
        }
        if (s_end >= 1.0) {
            break;
        }
        const int a = next_s.x == s_end ? 0 : (next_s.y == s_end ? 1 : 2);
        n[a] += step_n[a];
        next_s[a] += advance[a];
        if (a == 0) {
            ix = ix + step_n.x == nx ? 0 : (ix + step_n.x < 0 ? nx - 1 : ix + step_n.x);
        } else if (a == 1) {
            iy = iy + step_n.y == ny ? 0 : (iy + step_n.y < 0 ? ny - 1 : iy + step_n.y);
        }
        s = s_end;
        c = load_cell(n, ix, iy, dc, bilinear);
        if (bilinear) {
            f_start = c.empty ? 0.0 : (a == 2 || s_end <= 0.0 ? cell_value(c, c0, dc, n, s) : f_end);
        }
    }
    return depth;
}

// The fur intervals of a light ray o + t d, t >= 0, in order, each with whether it ends on the skin.
struct Intervals {
    uint count;
    vec2 t[REFERENCE_MAX_INTERVALS];
    bool ends_on_skin[REFERENCE_MAX_INTERVALS];
};

void add_interval(inout Intervals list, float t0, float t1, bool ends_on_skin) {
    t0 = max(t0, 0.0);
    if (t1 > t0) {
        if (list.count == REFERENCE_MAX_INTERVALS) {
            g_flags |= REFERENCE_TOO_MANY_INTERVALS;
            return;
        }
        list.t[list.count] = vec2(t0, t1);
        list.ends_on_skin[list.count] = ends_on_skin;
        ++list.count;
    }
}

bool in_fur(ShellPoint s) {
    return s.h >= 0.0 && s.h <= 1.0;
}

// The torus's intervals by sphere tracing to the fur and steps of L / 16 with bisection inside it, as the
// CPU twin; the epsilon is the float resolution's (params.limits.z) rather than 1e-7 L.
void torus_intervals(vec3 o, vec3 d, bool stop_at_skin, inout Intervals list) {
    const float length_l = params.fur.x;
    const float epsilon = params.limits.z;
    const float bracket = length_l / 16.0;
    float t = 0.0;
    while (next_iteration()) {
        const vec3 p = o + t * d;
        const ShellPoint s = shell_point(p);
        if (!in_fur(s)) {
            if (length(p) > params.limits.y && dot(p, d) > 0.0) {
                return;
            }
            const float distance = (s.h > 1.0 ? s.h - 1.0 : -s.h) * length_l;
            const ShellPoint ahead = shell_point(o + (t + epsilon) * d);
            const bool entering = s.h > 1.0 ? ahead.h < s.h : ahead.h > s.h;
            if (!(distance < epsilon && entering)) {
                t += max(distance, epsilon);
                continue;
            }
        }
        const float start = t;
        float h = s.h; // at t
        while (next_iteration()) {
            // min(h, 1 - h) L: the exact distance to the nearer of the fur's two tori (as the CPU twin).
            const float te = t + max(bracket, min(h, 1.0 - h) * length_l);
            const ShellPoint se = shell_point(o + te * d);
            if (in_fur(se)) {
                t = te;
                h = se.h;
                continue;
            }
            float lo = t;
            float hi = te;
            for (int i = 0; i < 40 && hi - lo > 1e-7 * max(1.0, abs(hi)) && next_iteration(); ++i) {
                const float mid = 0.5 * (lo + hi);
                if (mid <= lo || mid >= hi) {
                    break;
                }
                if (in_fur(shell_point(o + mid * d))) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if (lo > start) {
                add_interval(list, start, lo, se.h < 0.0);
                if (se.h < 0.0 && stop_at_skin) {
                    return;
                }
            }
            t = hi + epsilon;
            break;
        }
        if (g_flags != 0u) {
            return;
        }
    }
}

Intervals light_intervals(vec3 o, vec3 d, bool stop_at_skin) {
    Intervals list;
    list.count = 0u;
    const float length_l = params.fur.x;
    if (params.kind == REFERENCE_PLANE) {
        const float half_size = 0.5 * params.surface.x;
        const vec3 lo = vec3(-half_size, -half_size, 0.0);
        const vec3 hi = vec3(half_size, half_size, length_l);
        float enter = -NEVER;
        float exit_t = NEVER;
        bool exit_on_skin = false;
        [[unroll]] for (int a = 0; a < 3; ++a) {
            if (d[a] == 0.0) {
                if (o[a] < lo[a] || o[a] > hi[a]) {
                    return list;
                }
                continue;
            }
            const float ta = (lo[a] - o[a]) / d[a];
            const float tb = (hi[a] - o[a]) / d[a];
            enter = max(enter, min(ta, tb));
            const float far_t = max(ta, tb);
            if (far_t < exit_t) {
                exit_t = far_t;
                exit_on_skin = a == 2 && d[a] < 0.0;
            } else if (far_t == exit_t && a == 2 && d[a] < 0.0) {
                exit_on_skin = true;
            }
        }
        add_interval(list, enter, exit_t, exit_on_skin);
    } else if (params.kind == REFERENCE_SPHERE) {
        const float b = dot(o, d);
        const float oo = dot(o, o);
        const float outer = params.surface.x + length_l;
        const float disc = b * b - (oo - outer * outer);
        if (!(disc > 0.0)) {
            return list;
        }
        const float root = sqrt(disc);
        const float ta = -b - root;
        const float tb = -b + root;
        const float disc_skin = b * b - (oo - params.surface.x * params.surface.x);
        if (disc_skin > 0.0) {
            const float root_skin = sqrt(disc_skin);
            const uint before = list.count;
            add_interval(list, ta, -b - root_skin, true);
            if (!(stop_at_skin && list.count > before && list.ends_on_skin[list.count - 1u])) {
                add_interval(list, -b + root_skin, tb, false);
            }
        } else {
            add_interval(list, ta, tb, false);
        }
    } else {
        torus_intervals(o, d, stop_at_skin, list);
    }
    return list;
}

// integral rho dl along o + t d over [t0, t1] in chords of at most params.march.x voxels per volume axis,
// each the straight volume segment between its exactly mapped ends.
float march_depth(vec3 o, vec3 d, float t0, float t1, float limit) {
    const float step_voxels = params.march.x;
    const float min_chord = params.march.z;
    float t = t0;
    ShellPoint s0 = shell_point(o + t * d);
    vec3 q0 = volume_point(s0);
    float dt = params.march.y;
    float depth = 0.0;
    while (t < t1 && next_iteration()) {
        float te;
        ShellPoint s1;
        vec3 q1;
        float stretch;
        while (next_iteration()) {
            te = min(t + dt, t1);
            s1 = shell_point(o + te * d);
            q1 = chord_end(s0, q0, s1);
            stretch = volume_stretch(q1 - q0);
            if (stretch <= step_voxels || dt <= min_chord) {
                break;
            }
            dt = max(min_chord, (te - t) * 0.9 * step_voxels / stretch);
        }
        depth += chord_depth(q0, q1, limit - depth);
        if (depth > limit || g_flags != 0u) {
            return depth;
        }
        if (stretch < 0.5 * step_voxels) {
            dt *= 1.5;
        }
        t = te;
        s0 = s1;
        q0 = q1;
    }
    return depth;
}

// T(p, w): 0 where the ray is blocked by the skin (opaque) or by the optical-depth cut.
float transmittance(vec3 p, vec3 w, bool on_skin) {
    const bool below_open = params.below_open != 0u;
    if (on_skin && !below_open && dot(w, skin_normal(p)) <= 0.0) {
        return 0.0;
    }
    const Intervals list = light_intervals(p, w, !below_open);
    if (!below_open) {
        for (uint i = 0u; i < list.count; ++i) {
            if (list.ends_on_skin[i]) {
                return 0.0;
            }
        }
    }
    if (params.empty != 0u) {
        return 1.0;
    }
    const float limit = params.limits.x;
    float depth = 0.0;
    for (uint i = 0u; i < list.count; ++i) {
        const vec2 interval = list.t[i];
        if (params.kind == REFERENCE_PLANE) {
            // Affine shell space: one exact chord.
            depth += chord_depth(volume_point(shell_point(p + interval.x * w)),
                                 volume_point(shell_point(p + interval.y * w)), limit - depth);
        } else {
            depth += march_depth(p, w, interval.x, interval.y, limit - depth);
        }
        if (depth > limit) {
            return 0.0;
        }
    }
    return exp(-params.fur.w * depth);
}

shared vec3 g_partial[REFERENCE_GROUP_SIZE];
shared uint g_group_flags;

void main() {
    const uint lane = gl_LocalInvocationID.x;
    const uint index = gl_WorkGroupID.x + gl_WorkGroupID.y * push.groups_x;
    const bool in_range = index < push.count;
    if (lane == 0u) {
        g_group_flags = 0u;
    }
    vec3 sum = vec3(0.0);
    if (in_range) {
        const vec4 query = queries[push.first + index];
        for (uint i = lane; i < params.source_count && g_flags == 0u; i += REFERENCE_GROUP_SIZE) {
            const float t = transmittance(query.xyz, sources[2u * i].xyz, query.w != 0.0);
            sum += sources[2u * i + 1u].xyz * t;
        }
    }
    g_partial[lane] = sum;
    barrier();
    if (g_flags != 0u) {
        atomicOr(g_group_flags, g_flags);
    }
    [[unroll]] for (uint width = REFERENCE_GROUP_SIZE / 2u; width > 0u; width /= 2u) {
        if (lane < width) {
            g_partial[lane] += g_partial[lane + width];
        }
        barrier();
    }
    if (lane == 0u && in_range) {
        results[push.first + index] = vec4(g_partial[0], float(g_group_flags));
    }
}
