# The words of the task and session contracts (task actions, task events, session event kinds)
# as enums, with their one wire spelling. Pure (no DDS): the study libraries use it as well as the
# services; a test checks the spelling against the constants of idl/Task.idl and idl/Session.idl.
add_library(ceac_contracts STATIC contracts.cpp)
target_include_directories(ceac_contracts PUBLIC ${CMAKE_SOURCE_DIR}/common)
