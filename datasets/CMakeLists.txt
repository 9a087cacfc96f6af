# datasets: the FrameSource interface and the Replica / TUM RGB-D / ScanNet / synthetic loaders.
unislam_add_library(unislam_datasets
  SOURCES dataset_options.cpp dataset_config.cpp dataset_init.cpp frame_source.cpp sequence_source.cpp prefetch.cpp replica.cpp tum.cpp
          scannet.cpp dataset.cpp
  DEPS unislam_core
  PRIVATE_DEPS ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads)
