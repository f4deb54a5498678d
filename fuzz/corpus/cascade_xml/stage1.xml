<?xml version="1.0"?>
<opencv_storage>
<stage1>
  <maxWeakCount>5</maxWeakCount>
  <stageThreshold>-1.4758126735687256e+00</stageThreshold>
  <weakClassifiers>
    <_>
      <internalNodes>
        0 -1 15097 4.3424448370933533e-01</internalNodes>
      <leafValues>
        -8.7855786085128784e-01 9.5515692234039307e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 45805 -3.6765813827514648e-02</internalNodes>
      <leafValues>
        7.3422485589981079e-01 -7.3145937919616699e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 22809 6.9384992122650146e-02</internalNodes>
      <leafValues>
        -5.0526219606399536e-01 7.5268584489822388e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 45779 -4.0489854291081429e-03</internalNodes>
      <leafValues>
        -9.7587025165557861e-01 2.9807531833648682e-01</leafValues></_>
    <_>
      <internalNodes>
        0 -1 21963 7.3681939393281937e-03</internalNodes>
      <leafValues>
        3.4140619635581970e-01 -9.2769873142242432e-01</leafValues></_></weakClassifiers></stage1>
</opencv_storage>
