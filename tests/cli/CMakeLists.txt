needle_add_test(cli LIBS nlohmann_json::nlohmann_json)
