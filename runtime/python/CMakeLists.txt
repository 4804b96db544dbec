# The Python package omni (runtime/python/README.md): the pybind11 module omni._omni plus the
# package's Python files, laid out in build/python/omni/ so PYTHONPATH=build/python imports
# it from the build tree; `cmake --install` puts it under lib/python3/dist-packages/omni.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(omni_python MODULE NO_EXTRAS omni_module.cpp)  # NO_EXTRAS: no LTO, no strip
target_link_libraries(omni_python PRIVATE omni)
set(OMNI_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/omni)
set_target_properties(omni_python PROPERTIES OUTPUT_NAME _omni LIBRARY_OUTPUT_DIRECTORY ${OMNI_PYTHON_DIR}
                                             INSTALL_RPATH "$ORIGIN/../../..")
file(GLOB OMNI_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/omni/*.py)
foreach(file ${OMNI_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${OMNI_PYTHON_DIR}/${name} COPYONLY)
endforeach()

set(OMNI_PYTHON_INSTALL_DIR lib/python3/dist-packages/omni)
install(TARGETS omni_python LIBRARY DESTINATION ${OMNI_PYTHON_INSTALL_DIR})
install(FILES ${OMNI_PYTHON_FILES} DESTINATION ${OMNI_PYTHON_INSTALL_DIR})
