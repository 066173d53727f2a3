#pragma once
// One macro marks every function that the CPU and the CUDA backend share, so the physics and
// the costs exist once. nvcc defines __CUDACC__; a plain C++ compiler sees ordinary inline code.
#if defined(__CUDACC__)
#define MPPI_HD __host__ __device__ __forceinline__
#else
#define MPPI_HD inline
#endif
