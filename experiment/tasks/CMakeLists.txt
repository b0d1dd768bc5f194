# Task geometry and logic of the drawing / reaching task server: pure (Eigen only, no DDS/OpenCV).
add_library(ceac_tasks STATIC geometry.cpp drawing.cpp reaching.cpp calibration.cpp session.cpp
                             feedback.cpp)
ceac_target_headers(ceac_tasks tasks ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_tasks PUBLIC ceac_contracts ceac_util Eigen3::Eigen)

# Rendering of the participant's screen with OpenCV, and the screen record (video + frame times,
# snapshots) written on its own thread.
find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio imgcodecs)
find_package(Threads REQUIRED)
add_library(ceac_tasks_render STATIC render.cpp recorder.cpp)
# render.hpp / recorder.hpp sit in tasks/ and are reached through ceac_tasks' include root.
target_include_directories(ceac_tasks_render PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ceac_tasks_render PUBLIC ceac_tasks opencv_core opencv_imgproc
                                               opencv_videoio opencv_imgcodecs Threads::Threads)

# The lab display window (SDL2, vsync). Debian: libsdl2-dev.
find_package(SDL2 REQUIRED)
add_library(ceac_tasks_sdl STATIC sdl_window.cpp)
ceac_target_headers(ceac_tasks_sdl tasks ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_tasks_sdl PUBLIC opencv_core PRIVATE SDL2::SDL2)
