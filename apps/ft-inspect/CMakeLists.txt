facetrack_add_app(NAME ft-inspect SOURCES main.cpp)
