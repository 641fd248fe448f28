<library path="lib/libagsp_predictor_nodelet">
  <class name="agsp_predictor/PredictorNodelet" type="agsp::predictor::PredictorNodelet" base_class_type="nodelet::Nodelet">
    <description>AGSP predictor: keeps the last seq_len states and publishes the predicted dV for every AntState; hot-swaps weights.</description>
  </class>
</library>
