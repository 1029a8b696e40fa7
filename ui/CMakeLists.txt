# libparallax_ui arrives with the desktop application (Qt 5 + VTK); nothing to build yet.
