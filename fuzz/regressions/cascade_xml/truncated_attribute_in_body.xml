<?xml a="1" ?>
<opencv_storage>
<params b=