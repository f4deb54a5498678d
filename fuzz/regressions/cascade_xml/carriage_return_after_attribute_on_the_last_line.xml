<?xml version="1.0"?>
<opencv_storage a="1">