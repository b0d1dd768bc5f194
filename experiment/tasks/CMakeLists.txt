# Task geometry and logic of the drawing / reaching task server: pure (Eigen only, no DDS/OpenCV).
add_library(ceac_tasks STATIC geometry.cpp drawing.cpp reaching.cpp calibration.cpp session.cpp
                             feedback.cpp)
target_include_directories(ceac_tasks PUBLIC ${CMAKE_SOURCE_DIR}/experiment)
target_link_libraries(ceac_tasks PUBLIC ceac_contracts ceac_util Eigen3::Eigen)

# Rendering of the participant's screen with OpenCV (window or headless PNG / MJPG video).
find_package(OpenCV REQUIRED COMPONENTS core imgproc highgui videoio imgcodecs)
add_library(ceac_tasks_render STATIC render.cpp)
target_include_directories(ceac_tasks_render PUBLIC ${CMAKE_SOURCE_DIR}/experiment
                                                    ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ceac_tasks_render PUBLIC ceac_tasks opencv_core opencv_imgproc
                                               opencv_highgui opencv_videoio opencv_imgcodecs)
