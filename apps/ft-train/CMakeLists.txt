facetrack_add_app(NAME ft-train SOURCES main.cpp)
