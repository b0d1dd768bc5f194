# The words of the task and session contracts (task actions, task events, session event kinds)
# as enums, with their one wire spelling. Pure (no DDS): the study libraries use it as well as the
# services; a test checks the spelling against the constants of idl/Task.idl and idl/Session.idl.
add_library(ceac_contracts STATIC contracts.cpp)
ceac_target_headers(ceac_contracts contracts ${CMAKE_CURRENT_SOURCE_DIR})
