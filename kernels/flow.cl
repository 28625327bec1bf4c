// placeholder until the OpenCL backend lands
