# libtorch modules and training: the part-wise RVQ-VAE, checkpoints, the training loop.
# torch/torch.h is included only by the .cpp files that need it (about 15 s of compile each);
# the torch-free headers (rvq_config.h, train.h, tokenizer.h) keep tools and tests that only
# run a model free of it.
find_package(Torch REQUIRED)
sh_library(NAME nn DIR ${CMAKE_CURRENT_SOURCE_DIR}
  DEPS sh::clips sh::datasets sh::audio sh::body sh::motion sh::io sh::core ${TORCH_LIBRARIES})
target_compile_options(sh_nn PUBLIC ${TORCH_CXX_FLAGS})
# find_package's imported targets (torch, torch_cpu, c10, ...) are local to this folder; the
# tools, tests and benchmarks that link sh::nn live elsewhere, so make them global.
get_property(_nn_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(_t ${_nn_imported})
  get_target_property(_global ${_t} IMPORTED_GLOBAL)
  if(NOT _global)
    set_target_properties(${_t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()
# SUNDIALS ARKODE integrates the flow-matching baseline adaptively (sh/nn/flow.h).
find_path(SUNDIALS_INCLUDE_DIR arkode/arkode_erkstep.h REQUIRED)
find_library(SUNDIALS_ARKODE_LIB sundials_arkode REQUIRED)
find_library(SUNDIALS_NVECSERIAL_LIB sundials_nvecserial REQUIRED)
target_include_directories(sh_nn PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(sh_nn PRIVATE ${SUNDIALS_ARKODE_LIB} ${SUNDIALS_NVECSERIAL_LIB})
