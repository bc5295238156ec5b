facetrack_add_app(NAME ft-retarget SOURCES main.cpp DEPS opencv_videoio opencv_imgproc)
# In a build tree the shipped prior is found in the source's models/ folder.
target_compile_definitions(ft-retarget PRIVATE FACETRACK_SOURCE_MODELS_DIR="${PROJECT_SOURCE_DIR}/models")
