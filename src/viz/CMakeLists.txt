needle_add_stage(viz DEPENDS needle_core needle_corridor needle_scenario
                 PRIVATE_DEPENDS nlohmann_json::nlohmann_json)

# The page template (viz/report_template.html) is compiled into the library, so a report
# needs only three.js at run time (read from Debian's libjs-three install path).
set(needle_viz_template ${PROJECT_SOURCE_DIR}/viz/report_template.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${needle_viz_template})
file(READ ${needle_viz_template} NEEDLE_VIZ_TEMPLATE)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/report_template.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/report_template.cpp @ONLY)
target_sources(needle_viz PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/report_template.cpp)
