semesh_add_plugin(onnx_segmenter SOURCES onnx_segmenter.cpp segmentation_model.cpp mask_decoding.cpp
  LIBRARIES opencv_dnn opencv_imgproc)
