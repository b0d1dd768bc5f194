# Task geometry and logic of the drawing / reaching task server: pure (Eigen only, no DDS/OpenCV).
add_library(ceac_tasks STATIC geometry.cpp drawing.cpp reaching.cpp calibration.cpp session.cpp
                             feedback.cpp)
target_include_directories(ceac_tasks PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_tasks PUBLIC ceac_contracts ceac_util Eigen3::Eigen)

# Rendering of the participant's screen with OpenCV, and the screen record (video + frame times,
# snapshots) written on its own thread.
find_package(OpenCV REQUIRED COMPONENTS core imgproc videoio imgcodecs)
find_package(Threads REQUIRED)
add_library(ceac_tasks_render STATIC render.cpp recorder.cpp)
target_include_directories(ceac_tasks_render PUBLIC ${CMAKE_SOURCE_DIR}/experiment
                                                    ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ceac_tasks_render PUBLIC ceac_tasks opencv_core opencv_imgproc
                                               opencv_videoio opencv_imgcodecs Threads::Threads)

# The lab display window (SDL2, vsync). Debian: libsdl2-dev.
find_package(SDL2 REQUIRED)
add_library(ceac_tasks_sdl STATIC sdl_window.cpp)
target_include_directories(ceac_tasks_sdl PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_tasks_sdl PUBLIC opencv_core PRIVATE SDL2::SDL2)
