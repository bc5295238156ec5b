facetrack_add_test(NAME test_track SOURCES test_profile_views.cpp LABELS track)
