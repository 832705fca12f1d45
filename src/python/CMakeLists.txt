# hitf (Python): the same C++ as a Python package, built into build/python/hitf/ (import it with
# PYTHONPATH=build/python). _hitf is the compiled module; hitf/__init__.py adds the pure-Python helpers.
pybind11_add_module(hitf_python MODULE hitf_module.cc)
set_target_properties(hitf_python PROPERTIES OUTPUT_NAME _hitf LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/hitf)
target_include_directories(hitf_python PRIVATE ${HITF_SOURCE_ROOT}/src ${HITF_SOURCE_ROOT})
target_link_libraries(hitf_python PRIVATE hitf_harness hitf_reasoning hitf_sim hitf_common)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/hitf/__init__.py ${CMAKE_BINARY_DIR}/python/hitf/__init__.py COPYONLY)
