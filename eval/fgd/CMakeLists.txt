# The FGD feature extractor (libtorch): the skeleton-convolution motion autoencoder, its training
# and features. Kept out of sh_eval so the metrics stay torch-free.
sh_library(NAME fgd DIR ${CMAKE_CURRENT_SOURCE_DIR} DEPS sh::eval sh::clips sh::motion sh::core PRIVATE_DEPS sh::nn ${TORCH_LIBRARIES})
