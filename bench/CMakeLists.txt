# Google Benchmark microbenchmarks: each bench_<module>.cmake registers its executables.
file(GLOB _bench_parts "${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cmake")
list(SORT _bench_parts)
foreach(part ${_bench_parts})
  include("${part}")
endforeach()
