facetrack_add_app(NAME ft-train-prior SOURCES main.cpp)
