add_library(mppi_optimizer STATIC
  course_flight_reference.cpp
  delay_compensator.cpp
  linear_waypoint_reference.cpp
  path_speed_profile.cpp
  input_smoother.cpp
  primitive_waypoint_reference.cpp
  thread_pool.cpp
  cpu_rollout_backend.cpp
  mppi_optimizer.cpp
  waypoint_controller.cpp
  gpu_batcher.cpp
  cuda_rollout_backend.cpp)
add_library(mppi::optimizer ALIAS mppi_optimizer)
target_link_libraries(mppi_optimizer PUBLIC mppi::core Threads::Threads PRIVATE mppi_warnings mppi_cpu_arch)

# The CUDA runner: the .cu file where nvcc exists (CI compiles it too), else a stub that
# reports no device, so every other target builds the same way in both cases.
if(MPPI_HAVE_CUDA)
  add_library(mppi_cuda STATIC cuda_batch_runner.cu)
  set_target_properties(mppi_cuda PROPERTIES CUDA_ARCHITECTURES "${CMAKE_CUDA_ARCHITECTURES}")
  # No contraction of multiplies and adds into FMAs: where nvcc contracts depends on the code
  # around the physics, so two kernels (split or not, inputs stored or regenerated) rounded one
  # rollout differently and a drone's bits changed with its batch (docs/gpu.md, 2026-12-21). Each
  # multiply and add rounded as written gives the same bits in every kernel (0.5 us of the
  # K = 512 iteration on an H100). The CPU backend is another compiler's contraction
  # (-march=x86-64-v3 has FMA); the parity tests compare it within tolerances, not bits.
  target_compile_options(mppi_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -Xptxas=-warn-spills
                                           --fmad=false>)
  target_link_libraries(mppi_cuda PUBLIC CUDA::cudart_static)
  # Fast math (approximate division, sqrt, exp, log; flush to zero) makes the iteration clearly
  # faster (docs/gpu.md, "Fast math"); the CPU/GPU parity tests pass with it.
  option(MPPI_CUDA_FAST_MATH "Compile the CUDA rollouts with --use_fast_math (parity still tested)" ON)
  if(MPPI_CUDA_FAST_MATH)
    target_compile_options(mppi_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:--use_fast_math>)
    target_compile_definitions(mppi_cuda PRIVATE MPPI_CUDA_FAST_MATH=1)  # nvcc defines no macro for it
  endif()
else()
  add_library(mppi_cuda STATIC cuda_unavailable.cpp)
endif()
add_library(mppi::cuda ALIAS mppi_cuda)
target_link_libraries(mppi_cuda PUBLIC mppi::core)
target_link_libraries(mppi_optimizer PUBLIC mppi_cuda)
