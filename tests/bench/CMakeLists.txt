# hgp-bench: latency and throughput figures of the runtime and the daemon (never a test).
add_executable(hgp-bench hgp_bench.cpp bench_batch.cpp bench_daemon.cpp bench_samples.cpp bench_reduction.cpp
                         private_netns.cpp stall_probe.cpp)
target_include_directories(hgp-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/lib)
target_link_libraries(hgp-bench PRIVATE hgp_runtime_internal hgp_model_writer libsvm::svm hgp_client hgpd_server)
target_compile_options(hgp-bench PRIVATE -ffp-contract=off)
add_dependencies(hgp-bench hgpd)  # hgp-bench daemon starts the hgpd next to it
