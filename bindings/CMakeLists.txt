# The one private extension, beltcore._core: thin adapters over the C++ modules.
pybind11_add_module(_core MODULE module.cpp)
target_link_libraries(_core PRIVATE beltcore_pipeline beltcore_acoustics)
install(TARGETS _core LIBRARY DESTINATION beltcore)
