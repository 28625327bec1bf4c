// placeholder until the GL backend lands
