semesh_add_plugin(usd SOURCES usd_exporter.cpp usdz_package.cpp LIBRARIES Boost::filesystem ZLIB::ZLIB TBB::tbb)
