# The inpainter interface and the two classical inpainters (no LibTorch), and, as a second
# target, the learned inpainter with the factory that knows all three (links LibTorch via nn/).
eyelevel_module(inpaint
  SOURCES inpainter.cc diffusion.cc exemplar.cc
  DEPS eyelevel_image opencv_core opencv_imgproc opencv_photo
  TESTS inpainter_test.cc diffusion_test.cc exemplar_test.cc learned_test.cc
  TEST_DEPS eyelevel_metrics eyelevel_inpaint_learned)
eyelevel_module(inpaint_learned
  SOURCES learned.cc factory.cc
  DEPS eyelevel_inpaint eyelevel_nn)
