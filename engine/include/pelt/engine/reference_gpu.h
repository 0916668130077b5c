#pragma once

// The reference renderer's light integral on the GPU (docs/accuracy.md "The light integral on the GPU"):
// the view rays are marched on the CPU, in double precision, as ReferenceRenderer::render does; the light
// arriving at each of their samples, where almost all of the reference's time goes, is integrated by a
// compute pass (shaders/render/reference_light.comp) over the same medium, sources and chords, in float.
// The CPU's ReferenceRenderer::incident is its twin.

#include <cstdint>
#include <optional>
#include <span>

#include <glm/vec3.hpp>

#include "pelt/engine/reference.h"
#include "pelt/gpu/buffer.h"
#include "pelt/gpu/buffer_view.h"
#include "pelt/gpu/compute_pipeline.h"

namespace pelt::gpu {
class Context;
}

namespace pelt::engine {

class ReferenceLightGpu final : public IncidentLight {
public:
    // Uploads the renderer's medium and sources; `renderer` and `ctx` must outlive this. Throws
    // pelt::Error when the density exceeds the device's texel-buffer elements or the sources its
    // storage-buffer range.
    ReferenceLightGpu(const gpu::Context& ctx, const ReferenceRenderer& renderer);

    // One workgroup per sample, in dispatches of at most `queries_per_submission` samples. Throws
    // pelt::Error, naming the sample, when the pass could not integrate one of its light rays within the
    // device's loop budget (nothing is silently cut short).
    void evaluate(std::span<const EmissionSample> samples, std::span<glm::dvec3> incident) const override;
    // The highlight is not integrated here: IncidentLight's default refuses samples that ask for it.
    using IncidentLight::evaluate;

    static constexpr uint32_t queries_per_submission = 1u << 16;

private:
    const gpu::Context& ctx_;
    gpu::Buffer params_;
    gpu::Buffer density_;
    std::optional<gpu::BufferView> density_texels_; // made once density_ holds the voxels
    gpu::Buffer sources_;
    gpu::ComputePipeline pipeline_;
};

// ReferenceRenderer(scene, bake, options).render(width, height, &ReferenceLightGpu(ctx, renderer)).
ReferenceImage render_reference_gpu(const gpu::Context& ctx, const ReferenceScene& scene,
                                    const bake::BakeResult& bake, uint32_t width, uint32_t height,
                                    const ReferenceOptions& options = {});

} // namespace pelt::engine
