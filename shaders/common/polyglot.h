// Polyglot support: the headers in shaders/common compile both as GLSL (in the compute shaders) and as
// C++ (in the CPU twins), so a stage's math is written once. C++ includes them inside
// namespace pelt::shader with GLM's types and functions in scope (see shaders/common/cxx.h).
//
// Conventions for shared code:
//   - functions return values; out/inout parameters go through PELT_OUT / PELT_INOUT;
//   - fixed-size arrays are passed with PELT_IN_ARRAY / PELT_OUT_ARRAY / PELT_INOUT_ARRAY;
//   - a storage buffer that GLSL reaches as a global is passed explicitly in C++ with PELT_BUFFER_ARG and
//     PELT_BUFFER_PASS (both expand to nothing in GLSL);
//   - every function is declared PELT_FN (inline in C++);
//   - every loop iteration counts against the shader loop budget (bake/include/pelt/bake/limits.h):
//     loops run very many times per invocation have constant trip counts and are marked PELT_UNROLL;
//     loops around large bodies are marked PELT_DONT_UNROLL, since unrolled copies of big code spill
//     registers on SIMD devices (docs/bake.md "Why lavapipe does not beat the CPU twin (profiled)");
//   - no struct constructors, no pointers, no integer % on negative numbers.
#ifndef PELT_POLYGLOT_H
#define PELT_POLYGLOT_H

#ifdef __cplusplus
#define PELT_OUT(T) T&
#define PELT_INOUT(T) T&
#define PELT_IN_ARRAY(T, name, N) const T(&name)[N]
#define PELT_OUT_ARRAY(T, name, N) T(&name)[N]
#define PELT_INOUT_ARRAY(T, name, N) T(&name)[N]
#define PELT_BUFFER_ARG(T, name) const T *name,
#define PELT_BUFFER_PASS(name) name,
#define PELT_CONST static constexpr
#define PELT_FN inline
#define PELT_UNROLL
#define PELT_DONT_UNROLL
#else
#define PELT_OUT(T) out T
#define PELT_INOUT(T) inout T
#define PELT_IN_ARRAY(T, name, N) in T name[N]
#define PELT_OUT_ARRAY(T, name, N) out T name[N]
#define PELT_INOUT_ARRAY(T, name, N) inout T name[N]
#define PELT_BUFFER_ARG(T, name)
#define PELT_BUFFER_PASS(name)
#define PELT_CONST const
#define PELT_FN
// Needs GL_EXT_control_flow_attributes in the shader.
#define PELT_UNROLL [[unroll]]
#define PELT_DONT_UNROLL [[dont_unroll]]
#endif

PELT_CONST float PELT_PI = 3.14159265358979323846f;

#endif
