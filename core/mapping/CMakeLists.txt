target_sources(splatmap_core PRIVATE depth_seeding.cpp)
