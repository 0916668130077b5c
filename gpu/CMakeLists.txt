# pelt::gpu: the Vulkan layer shared by the bake and the renderer (context, owned handles, buffers,
# images, pipelines, barriers, timestamps), on top of pelt::core.
pelt_add_module(gpu PUBLIC pelt_core Vulkan::Vulkan)
