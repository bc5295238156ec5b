facetrack_add_app(NAME ft-train SOURCES main.cpp training_options.cpp)
