# Each subfolder is one plugin library (see its README for its parameters).
add_subdirectory(rosbag)
add_subdirectory(trajectory_file)
add_subdirectory(coco_panoptic)
add_subdirectory(label_image)
add_subdirectory(folder)
add_subdirectory(lio)
