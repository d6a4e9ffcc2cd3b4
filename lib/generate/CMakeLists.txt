# Streaming one-step generation: speech in, 333-d motion windows out, through a trained
# denoiser and the frozen RVQ decoders. The public header is torch-free; the .cpp includes torch.
sh_library(NAME generate DIR ${CMAKE_CURRENT_SOURCE_DIR}
           DEPS sh::nn sh::body sh::audio sh::io sh::motion sh::core)
