# Each subfolder is one plugin library.
