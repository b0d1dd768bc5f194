# Task geometry and logic of the drawing / reaching task server: pure (Eigen only, no DDS/OpenCV).
add_library(ceac_tasks STATIC geometry.cpp drawing.cpp reaching.cpp calibration.cpp session.cpp)
ceac_target_headers(ceac_tasks tasks ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ceac_tasks PUBLIC ceac_contracts ceac_util Eigen3::Eigen)

# Rendering of the participant's screen with OpenCV (window or headless PNG / MJPG video).
find_package(OpenCV REQUIRED COMPONENTS core imgproc highgui videoio imgcodecs)
add_library(ceac_tasks_render STATIC render.cpp)
# render.hpp sits in tasks/ and is reached through ceac_tasks' include root.
target_include_directories(ceac_tasks_render PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ceac_tasks_render PUBLIC ceac_tasks opencv_core opencv_imgproc
                                               opencv_highgui opencv_videoio opencv_imgcodecs)
