# pelt::core: the generic pieces below everything else (errors, parallel loops, whole-file reading and
# atomic writing, SHA-256, point sets on the sphere). No Vulkan, nothing else of Pelt's.
# SHA-256 through OpenSSL's libcrypto (src/hash.cpp); glm for the point sets.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
pelt_add_module(core PUBLIC glm::glm Threads::Threads PRIVATE OpenSSL::Crypto)
