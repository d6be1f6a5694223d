# The browser test decodes Chromium's PNG screenshot with zlib (Debian zlib1g-dev).
find_package(ZLIB REQUIRED)
needle_add_test(viz LIBS needle_viz nlohmann_json::nlohmann_json ZLIB::ZLIB)
