#pragma once

// Reading glTF 2.0 accessors into plain arrays, private to the engine (docs/meshes.md): every storage that
// glTF 2.0 and KHR_mesh_quantization allow per use, sparse accessors, bounds and finiteness checked, and
// the compressed forms (EXT_meshopt_compression buffer views, KHR_draco_mesh_compression primitives)
// decoded into plain buffers first, so that the accessors read them like any other.
//
// Order of use: load_model (tinygltf, with the files it would refuse let through), then
// check_required_extensions, then decode_compression, then read_floats / read_uints per accessor.
//
// Messages name the file as given in `file`, which prefixes them as it is ("'<path>'", as the mesh
// loader writes it), and what an accessor is used for as given in `use` ("mesh 'tri' primitive 0
// POSITION").

#include <tiny_gltf.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace pelt::engine::gltf {

// What an accessor is read for: decides the accessor types and component types accepted.
enum class Semantic {
    position,
    normal,
    tangent,
    texcoord,
    color,
    joints,
    weights,
    indices,
    animation_input,
    animation_output,
    inverse_bind_matrices
};

// The most elements one accessor may have: 2^26 (67,108,864), above any mesh the renderer can draw with
// its shells. Refused before anything is allocated: an accessor without a buffer view (zeros) or with
// compressed data would otherwise make us allocate whatever its header claims.
constexpr size_t kMaxAccessorElements = size_t(1) << 26;

// The deepest nesting of arrays and objects load_model hands to tinygltf, whose reader recurses once a
// level (200,000 levels in `extras` overflowed the stack): 64, far above glTF's own (about 8, in an
// extension's attributes) and that of any real `extras`. Found by an iterative scan before anything parses.
constexpr size_t kMaxJsonDepth = 64;

// An accessor's values converted to float: `components` per element (1 SCALAR ... 16 MAT4, column-major),
// element after element.
struct Floats {
    uint32_t components = 0;
    size_t count = 0;
    std::vector<float> values; // count * components
};

// Parses `path` with `loader` (its image loader and other settings as the caller made them) into
// `model`. Decides .glb from the file's magic "glTF", not its name. Before tinygltf 2.7 sees the JSON,
// rewrites what it would refuse although the compression extensions make it valid: a buffer without
// uri that only EXT_meshopt_compression views use (its fallback buffer) gets a one-byte placeholder,
// and the indices accessor of a KHR_draco_mesh_compression primitive without a buffer view gets an
// empty placeholder view; decode_compression replaces both. Refuses a .glb buffer other than buffer 0
// without uri, which tinygltf would fill with the BIN chunk, and JSON nested deeper than kMaxJsonDepth.
// Throws pelt::Error "<file>: not a valid
// glTF 2.0 file: <tinygltf's message>" on failure.
void load_model(tinygltf::TinyGLTF& loader, tinygltf::Model& model, const std::filesystem::path& path,
                const std::string& file);

// Every extension in extensionsRequired must be one Pelt handles (KHR_mesh_quantization,
// KHR_texture_transform, KHR_draco_mesh_compression, EXT_meshopt_compression); the first other is an
// error naming it and listing those.
void check_required_extensions(const tinygltf::Model& model, const std::string& file);

// Decodes every EXT_meshopt_compression buffer view and every KHR_draco_mesh_compression primitive into
// new buffers, repointing the views (meshopt) and the primitives' accessors (draco) to them and removing
// the extension objects, so that a second call does nothing. Errors name the file, the buffer view or
// mesh/primitive, and the extension.
void decode_compression(tinygltf::Model& model, const std::string& file);

// The accessor's values as floats: normalized integers as glTF 2.0 maps them (signed byte max(c/127, -1),
// unsigned byte c/255, signed short max(c/32767, -1), unsigned short c/65535), integers that
// KHR_mesh_quantization allows unnormalized (POSITION, TEXCOORD) as their value. Accessor types per
// semantic: POSITION/NORMAL VEC3, TANGENT VEC4, TEXCOORD VEC2, COLOR VEC3 or VEC4, WEIGHTS VEC4,
// animation input SCALAR, animation output SCALAR/VEC3/VEC4, inverse bind matrices MAT4; indices and
// joints are read by read_uints. Sparse accessors are applied; without a buffer view the base is zeros.
// Every value must be finite.
Floats read_floats(const tinygltf::Model& model, int accessor, Semantic semantic, const std::string& file,
                   const std::string& use);

// Indices (SCALAR UNSIGNED_BYTE/SHORT/INT, components_expected 1) or joints (VEC4 UNSIGNED_BYTE/SHORT,
// components_expected 4), element after element; sparse-aware like read_floats. Range checks against a
// vertex or joint count are the caller's.
std::vector<uint32_t> read_uints(const tinygltf::Model& model, int accessor, Semantic semantic,
                                 const std::string& file, const std::string& use,
                                 uint32_t components_expected);

} // namespace pelt::engine::gltf
